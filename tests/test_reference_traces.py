"""Behaviour kept through refactors: the two cooperative sessions write, channel by channel, the
very bits of their reference. The skull's checksums were taken from traces of the code before
the session package was reshaped (issue Order 2); the peel's were retaken when its physics
changed on purpose (issue Order 4: Kendall's peel of an extensible flap, its clinical script and
adhesion field, the peel angle in `tissue/peel`), from that code's first run;
`controller/solve_us` is wall-clock time and differs run to run, so it is left out. The tissue's
old `tissue/state` row is compared as the named record that replaced it (`tissue/peel`); the skull
session has no tissue, so its all-NaN `tissue/state` is gone and nothing replaces it (the
reference file's `absent`). The freehand session's were taken when the mode was added (issue 14),
from its first run, `task/path_distance` among them; the channels it has no data for are its
`absent`. `operator/segment` (the script's segment, issue 15) was added from its first run, every
other channel's digest checked unchanged by that run. The forbidden-region (the only MeshBoundary
fixture) and surface-following (master loop, safety layer, mapping) sessions were added after the
performance branches (issues 14, 17), from their first 2 s (`durations_s`: the run is cheaper,
and the sinus's wall constraint is active from tick 1489), every channel but the excluded one;
their digests were the same on main (3c2cd62) and on the optimised code."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from teleop.session import load_session, run_session
from teleop.trace import read_events, read_trace

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = json.loads((Path(__file__).parent / "data" / "reference_traces.json").read_text())


def _digest(ticks: np.ndarray, values: np.ndarray) -> str:
    data = np.ascontiguousarray(ticks, dtype=np.int64).tobytes()
    return hashlib.sha256(data + np.ascontiguousarray(values, dtype=np.float64).tobytes()).hexdigest()


@pytest.mark.parametrize("session", sorted(REFERENCE["sessions"]))
def test_trace_is_bit_identical_to_the_reference(session: str, tmp_path: Path) -> None:
    config = load_session(ROOT / "configs" / "sessions" / f"{session}.yaml")
    trace = tmp_path / f"{session}.rrd"
    run_session(config, trace, duration=REFERENCE["durations_s"].get(session, REFERENCE["duration_s"]))
    channels = read_trace(trace)
    expected = REFERENCE["sessions"][session]
    found = {name: _digest(*channels[name]) for name in expected if name in channels}
    found["events"] = hashlib.sha256(json.dumps(read_events(trace)).encode()).hexdigest()
    changed = sorted(name for name in expected if found.get(name) != expected[name])
    assert not changed, f"channels that differ from the reference: {changed}"
    assert not set(REFERENCE["absent"].get(session, {})) & set(channels)
