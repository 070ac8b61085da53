"""Study executors' throughput (issue 15, docs/studies.md): the same short trials run with the
process pool at 1 and at 2 workers, and with a local Ray of 2 CPUs, in one run; prints one JSON
line: `trials_per_min_1`, `trials_per_min_2`, `parallel_efficiency` (the speed-up over 2: 1 is
perfect), `ray_overhead_s` (Ray's wall time per trial minus the pool's, both at 2). Each wall time
is the whole `run_study`: starting the workers (or Ray) included, as a user waits for it.
Run with `make bench`, or `python benchmarks/bench_study.py [--trials 8] [--duration 2.0]`."""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from teleop.study.config import load_study
from teleop.study.runner import run_study

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "sessions" / "skull_path_tracing.yaml"


def wall_s(study, out: Path, workers: int, executor: str = "local") -> float:
    """The wall time (s) of running every trial of `study` into the empty folder `out`."""
    start = time.perf_counter()
    result = run_study(study, out, workers=workers, executor=executor, progress=False)
    wall = time.perf_counter() - start
    if result.ran != len(result.rows) or result.failed:
        raise RuntimeError(f"{out}: {result.ran} trials ran, {result.failed} failed: not a clean run")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per trial")
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray executor")
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-study-") as folder:
        folder = Path(folder)
        path = folder / "bench.yaml"
        path.write_text(
            f"study: {{name: bench, base: {BASE}, duration: {arguments.duration},"
            f" trials: {arguments.trials}}}\n"
            "conditions: {guided: {}}\nmetrics: [path_error_mean_m, completion_s]\n"
        )
        study = load_study(path)
        one = wall_s(study, folder / "w1", 1)
        two = wall_s(study, folder / "w2", 2)
        ray = None if arguments.no_ray else wall_s(study, folder / "ray", 2, "ray")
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
            }
        )
    )


if __name__ == "__main__":
    main()
