"""Peak resident memory of whole sessions, each run by the `teleop` command line in a fresh
process; one JSON line.

- `peel_rss_mb_10s`, `peel_rss_mb_600s`: the membrane peel run for 10 s and 600 s simulated
  (the 600 s run takes about a minute); `rss_ratio_600_10` is their ratio, 1.0 when the memory
  does not grow with the duration (the trace is what can make it grow).
- `sinus_peak_rss_mb`: the sinus session (a 327,680-triangle cavity, its coal BVH and the
  controller's anatomy boundary) over its shipped duration; `sinus_process_s` that process's
  wall time, start-up and set-up included.

The peak is the run's process's own maximum resident set size (the summary's `peak_rss_mb`,
its `ru_maxrss`), in MB of 2^20 bytes: `os.wait4`'s figure for the child would be the largest
of it and its own children. The trace's writer is a process of the run's own
(teleop/trace_writer.py): its peak is the summary's `trace_writer.peak_rss_mb`, given apart
(`*_writer_rss_mb`): the run needs both at once, at most their sum.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_child(session: str, duration: float | None, folder: Path) -> tuple[float, float, float]:
    """Run `session` in a fresh `teleop` process: (its peak RSS in MB, its writer's, its wall
    time in s)."""
    trace = str(folder / f"{session}.rrd")
    command = [sys.executable, "-m", "teleop.cli", "run", session, "--trace", trace, "--json"]
    if duration is not None:
        command += ["--duration", str(duration)]
    with open(folder / "stderr.txt", "w+b") as stderr:
        start = time.perf_counter()
        process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=stderr)
        output = process.stdout.read()
        process.wait()
        elapsed = time.perf_counter() - start
        if process.returncode != 0:
            stderr.seek(0)
            tail = stderr.read().decode(errors="replace")[-2000:]
            raise SystemExit(f"bench_memory: `{' '.join(command)}` exited {process.returncode}:\n{tail}")
    summary = json.loads(output.decode().strip().splitlines()[-1])
    return summary["peak_rss_mb"], summary["trace_writer"]["peak_rss_mb"], elapsed


def main() -> None:
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        peel_10, writer_10, _ = run_child("membrane_peel", 10.0, folder)
        peel_600, writer_600, _ = run_child("membrane_peel", 600.0, folder)
        sinus, sinus_writer, sinus_s = run_child("sinus_forbidden_region", None, folder)
    print(
        json.dumps(
            {
                "peel_rss_mb_10s": round(peel_10, 1),
                "peel_rss_mb_600s": round(peel_600, 1),
                "rss_ratio_600_10": round(peel_600 / peel_10, 3),
                "peel_writer_rss_mb_10s": round(writer_10, 1),
                "peel_writer_rss_mb_600s": round(writer_600, 1),
                "writer_rss_ratio_600_10": round(writer_600 / writer_10, 3),
                "sinus_peak_rss_mb": round(sinus, 1),
                "sinus_writer_rss_mb": round(sinus_writer, 1),
                "sinus_process_s": round(sinus_s, 2),
            }
        )
    )


if __name__ == "__main__":
    main()
