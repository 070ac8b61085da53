"""Study executors' throughput (issue 15, docs/studies.md): the same short trials run with the
process pool at 1 and at 2 workers, and with a local Ray of 2 CPUs, in one run; prints one JSON
line: `trials_per_min_1`, `trials_per_min_2`, `parallel_efficiency` (the speed-up over 2: 1 is
perfect), `ray_overhead_s` (Ray's wall time per trial minus the pool's, both at 2), and `cpu_s_per_trial_1`,
`cpu_s_per_trial_2`: the CPU time (s, user + system) of each pool run per trial, this process's and
its children's (the workers, and any process of theirs), start-up included: unlike the wall time,
it does not depend on what else the machine runs. Each wall time is the whole `run_study`:
starting the workers (or Ray) included, as a user waits for it.
Run with `make bench`, or `python benchmarks/bench_study.py [--trials 8] [--duration 2.0]`."""

from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

from teleop.study.config import load_study
from teleop.study.runner import run_study

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "sessions" / "skull_path_tracing.yaml"


def cpu_s() -> float:
    """The CPU time (s) of this process and of its children reaped so far (a pool's workers are
    reaped when it shuts down, with the CPU time of the processes they reaped)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def wall_s(study, out: Path, workers: int, executor: str = "local") -> tuple[float, float]:
    """The wall time and the CPU time (s) of running every trial of `study` into the empty
    folder `out`."""
    start, cpu = time.perf_counter(), cpu_s()
    result = run_study(study, out, workers=workers, executor=executor, progress=False)
    wall = time.perf_counter() - start
    if result.ran != len(result.rows) or result.failed:
        raise RuntimeError(f"{out}: {result.ran} trials ran, {result.failed} failed: not a clean run")
    return wall, cpu_s() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per trial")
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray executor")
    arguments = parser.parse_args()
    # the report's plotting, imported by the first study's report only: imported here, so that
    # both runs are timed with the same parent (not at the top: the workers import this script)
    import teleop.study.plots  # noqa: F401

    with tempfile.TemporaryDirectory(prefix="bench-study-") as folder:
        folder = Path(folder)
        path = folder / "bench.yaml"
        path.write_text(
            f"study: {{name: bench, base: {BASE}, duration: {arguments.duration},"
            f" trials: {arguments.trials}}}\n"
            "conditions: {guided: {}}\nmetrics: [path_error_mean_m, completion_s]\n"
        )
        study = load_study(path)
        one, cpu_one = wall_s(study, folder / "w1", 1)
        two, cpu_two = wall_s(study, folder / "w2", 2)
        ray = None if arguments.no_ray else wall_s(study, folder / "ray", 2, "ray")[0]
    per_min = 60.0 * arguments.trials
    print(
        json.dumps(
            {
                "trials": arguments.trials,
                "trial_duration_s": arguments.duration,
                "trials_per_min_1": round(per_min / one, 2),
                "trials_per_min_2": round(per_min / two, 2),
                "parallel_efficiency": round(one / two / 2.0, 3),
                "ray_overhead_s": None if ray is None else round((ray - two) / arguments.trials, 3),
                "cpu_s_per_trial_1": round(cpu_one / arguments.trials, 3),
                "cpu_s_per_trial_2": round(cpu_two / arguments.trials, 3),
            }
        )
    )


if __name__ == "__main__":
    main()
