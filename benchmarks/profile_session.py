"""Where a session's tick spends its time: py-spy samples a `teleop run` of the session and this
script folds the samples under the pipeline's `tick` into inclusive and self shares per function.
Not a benchmark (`make bench` runs `bench_*.py` only): a tool for finding what to make faster.

    python benchmarks/profile_session.py configs/sessions/membrane_peel.yaml [--rate 1000] [--top 40]

Needs py-spy (the bench extra). The shares are of the samples taken inside `tick`, so the trace
writer's process and the session's build are left out. py-spy samples the Python stacks only:
a C call (stepSimulation, a daqp solve) counts as its Python caller's self time."""

from __future__ import annotations

import argparse
import collections
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

TICK = "tick ("  # the frame of a pipeline's tick in py-spy's raw (collapsed) stacks


def function_name(frame: str) -> str:
    """`Class.method (path/file.py:line)` -> `Class.method file.py` (all lines of a function as one)."""
    name, _, where = frame.partition(" (")
    return f"{name} {Path(where.split(':')[0]).name}" if where else name


def fold(lines) -> tuple[int, collections.Counter, collections.Counter]:
    """(samples inside a tick, inclusive samples per function, self samples per function) from
    py-spy's raw format: one `frame;frame;... count` line per distinct stack, root first."""
    inclusive: collections.Counter = collections.Counter()
    own: collections.Counter = collections.Counter()
    total = 0
    for line in lines:
        stack, _, count = line.rstrip().rpartition(" ")
        frames = stack.split(";")
        start = next((i for i, frame in enumerate(frames) if TICK in frame), None)
        if start is None or not count.isdigit():
            continue
        samples = int(count)
        names = [function_name(frame) for frame in frames[start:]]
        total += samples
        for name in set(names):  # a recursive function counts once per sample
            inclusive[name] += samples
        own[names[-1]] += samples
    return total, inclusive, own


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("session")
    parser.add_argument("--rate", type=int, default=1000, help="samples per second")
    parser.add_argument("--top", type=int, default=40)
    args = parser.parse_args()
    py_spy = shutil.which("py-spy") or str(Path(sys.executable).with_name("py-spy"))
    with tempfile.TemporaryDirectory() as folder:
        raw = Path(folder) / "samples.txt"
        command = [py_spy, "record", "-r", str(args.rate), "-f", "raw", "-o", str(raw), "--"]
        trace = str(Path(folder) / "t.rrd")
        command += [sys.executable, "-m", "teleop.cli", "run", args.session, "--trace", trace]
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        total, inclusive, own = fold(raw.read_text().splitlines())
    if not total:
        sys.exit("no samples inside a pipeline tick")
    print(f"{total} samples inside tick; % of them")
    for title, counts in (("inclusive", inclusive), ("self", own)):
        print(f"--- {title}")
        for name, samples in counts.most_common(args.top):
            print(f"{100 * samples / total:5.1f}  {name}")


if __name__ == "__main__":
    main()
