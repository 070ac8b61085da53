"""Simulated seconds per wall second for each shipped session, best of three runs, with the
per-tick split of each (operator, master loop / scaling, controller, physics, trace) and the
trace's cost off the loop. One JSON line.

- `realtime_factor`: session -> the best of the runs (as timeit takes the minimum: on a shared
  machine noise only adds time); `runs`: session -> every run's factor, so that the spread is in
  the output too.
- `split_us`: session -> stage -> us per tick, of the best run. `trace` is the loop's part of the
  trace: the rows written each tick, and each 0.25 s chunk's derived channels and its write into
  the writer's pipe.
- `trace_writer_cpu_us_per_tick`: session -> the writer process's CPU time per tick of the best
  run (docs/traces.md): the encoding of the chunks, on the other core, and its start-up (about
  0.8 s of imports)."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from teleop.session import load_session, run_session
from teleop.session.config import TICK_S

SESSIONS = Path(__file__).resolve().parents[1] / "configs" / "sessions"
RUNS = 3


def main() -> None:
    factors, runs, split, writer = {}, {}, {}, {}
    with tempfile.TemporaryDirectory() as folder:
        for path in sorted(SESSIONS.glob("*.yaml")):
            config = load_session(path)
            summaries = [run_session(config, Path(folder) / f"{path.stem}.rrd") for _ in range(RUNS)]
            best = max(summaries, key=lambda summary: summary["realtime_factor"])
            factors[config.name] = best["realtime_factor"]
            runs[config.name] = [summary["realtime_factor"] for summary in summaries]
            split[config.name] = best["split_us"]
            ticks = best["simulated_s"] / TICK_S
            writer[config.name] = round(best["trace_writer"]["cpu_s"] / ticks * 1e6, 2)
    print(
        json.dumps(
            {
                "realtime_factor": factors,
                "runs": runs,
                "split_us": split,
                "trace_writer_cpu_us_per_tick": writer,
            }
        )
    )


if __name__ == "__main__":
    main()
