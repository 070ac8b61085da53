"""Simulated seconds per wall second for each shipped session, and the per-tick split of the
membrane peel (operator, master loop / scaling, controller, physics, trace). One JSON line.

The membrane peel, whose figure has a target, runs three times: `realtime_factor` gives the
best run (as timeit takes the minimum: on a shared machine noise only adds time) and
`membrane_peel_runs` all three, so that the spread is in the output too."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from teleop.session import load_session, run_session

SESSIONS = Path(__file__).resolve().parents[1] / "configs" / "sessions"
PEEL_RUNS = 3


def main() -> None:
    factors, split, peel_runs = {}, {}, []
    with tempfile.TemporaryDirectory() as folder:
        for path in sorted(SESSIONS.glob("*.yaml")):
            config = load_session(path)
            runs = PEEL_RUNS if config.name == "membrane_peel" else 1
            summaries = [run_session(config, Path(folder) / f"{path.stem}.rrd") for _ in range(runs)]
            best = max(summaries, key=lambda summary: summary["realtime_factor"])
            factors[config.name] = best["realtime_factor"]
            if config.name == "membrane_peel":
                split = best["split_us"]
                peel_runs = [summary["realtime_factor"] for summary in summaries]
    print(json.dumps({"realtime_factor": factors, "membrane_peel_runs": peel_runs, "split_us": split}))


if __name__ == "__main__":
    main()
