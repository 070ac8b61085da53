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
  0.8 s of imports).
- `floor_us`: session -> the tick's PyBullet steps alone (`physics_substeps` calls of
  stepSimulation in the session's own world at its start pose, best of three blocks), the floor no
  Python can cut (in contact, as the sinus's shaft in its cavity, PyBullet's own step costs more);
  `floor_factor`: the real-time factor a tick of only that would give."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from teleop.admission import admit
from teleop.session import load_session, run_session
from teleop.session.build import build_session
from teleop.session.config import TICK_S

SESSIONS = Path(__file__).resolve().parents[1] / "configs" / "sessions"
RUNS = 3
FLOOR_TICKS = 2000


def floor_us(config, trace_path: Path) -> float:
    """us per tick of the session's physics steps alone, in its built world (the servos hold)."""
    session = build_session(
        config, trace_path, seed=config.seed, ticks=FLOOR_TICKS, admission=admit(config), watched=config.limit
    )
    world, substeps, blocks = session.world, config.physics_substeps, []
    try:
        for _ in range(3):
            start = time.perf_counter()
            for _ in range(FLOOR_TICKS * substeps):
                world.step()
            blocks.append((time.perf_counter() - start) / FLOOR_TICKS * 1e6)
    finally:
        session.trace.close(0)
        world.close()
    return min(blocks)


def main() -> None:
    factors, runs, split, writer, floor = {}, {}, {}, {}, {}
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
            floor[config.name] = round(floor_us(config, Path(folder) / "floor.rrd"), 1)
    print(
        json.dumps(
            {
                "realtime_factor": factors,
                "runs": runs,
                "split_us": split,
                "trace_writer_cpu_us_per_tick": writer,
                "floor_us": floor,
                "floor_factor": {name: round(TICK_S * 1e6 / us, 1) for name, us in floor.items()},
            }
        )
    )


if __name__ == "__main__":
    main()
