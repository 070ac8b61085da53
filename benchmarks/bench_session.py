"""Simulated seconds per wall second for each shipped session, and the per-tick split of the
membrane peel (operator, master loop / scaling, controller, physics, trace). One JSON line."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from teleop.session import load_session, run_session

SESSIONS = Path(__file__).resolve().parents[1] / "configs" / "sessions"


def main() -> None:
    factors, split = {}, {}
    with tempfile.TemporaryDirectory() as folder:
        for path in sorted(SESSIONS.glob("*.yaml")):
            summary = run_session(load_session(path), Path(folder) / f"{path.stem}.rrd")
            factors[summary["session"]] = summary["realtime_factor"]
            if summary["session"] == "membrane_peel":
                split = summary["split_us"]
    print(json.dumps({"realtime_factor": factors, "split_us": split}))


if __name__ == "__main__":
    main()
