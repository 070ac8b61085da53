"""Issue 14's test of freehand tools: a 60 s freehand hold shows tip tremor of 50-200 um RMS in
8-12 Hz (the range physiological tremor has at the tip of a hand-held instrument, docs/freehand.md);
the same hold through the steady-hand robot (cooperative mode, uForce admittance) shows at least
10 times less. Computed from the traces read back: the tip position band-passed to 8-12 Hz
(scipy.signal Butterworth, zero phase), RMS per axis, the first second (the hand settling) left
out. The hand's tremor is set to 100 um RMS per axis explicitly, whatever the operator's default."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import signal

from teleop.session import load_session, run_session
from teleop.trace import read_trace

HOLD_S = 60.0
HAND = {"tremor_amplitude": 1.0e-4}  # m RMS per axis; the rest: the operator's defaults
SCRIPT = [{"hold": HOLD_S}]
SESSIONS = {
    "freehand": {"session": {"mode": "freehand", "duration": HOLD_S, "seed": 1}},
    # The steady-hand robot as the shipped cooperative sessions drive it (skull_path_tracing's
    # admittance), in free space and unguided: only the admittance stands between hand and tip.
    "cooperative": {
        "session": {"mode": "cooperative", "duration": HOLD_S, "seed": 1},
        "sim": {"robot": {"kind": "steady_hand"}},
        "scaling": {"mode": "cooperative", "admittance": {"alpha": 0.004, "gamma": 500.0}},
    },
}


def _tremor_rms(trace: Path) -> np.ndarray:
    """RMS (m) per axis of the tip position in 8-12 Hz, after the first second."""
    ticks, position = read_trace(trace)["tip/position"]
    assert len(ticks) == round(HOLD_S * 1000)
    band = signal.butter(4, (8.0, 12.0), btype="bandpass", fs=1000.0, output="sos")
    tremor = signal.sosfiltfilt(band, position, axis=0)[1000:]
    return np.sqrt(np.mean(tremor**2, axis=0))


@pytest.fixture(scope="module")
def tremor(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    folder = tmp_path_factory.mktemp("tremor")
    found = {}
    for mode, document in SESSIONS.items():
        path = folder / f"{mode}.yaml"
        path.write_text(yaml.safe_dump({**document, "operator": {"hand": HAND, "script": SCRIPT}}))
        run_session(load_session(path), folder / f"{mode}.rrd")
        found[mode] = _tremor_rms(folder / f"{mode}.rrd")
    return found


def test_a_freehand_hold_shows_the_tip_tremor_of_the_literature(tremor: dict[str, np.ndarray]) -> None:
    assert np.all((tremor["freehand"] >= 50e-6) & (tremor["freehand"] <= 200e-6)), tremor["freehand"]


def test_the_steady_hand_robot_holds_the_tip_at_least_ten_times_stiller(
    tremor: dict[str, np.ndarray],
) -> None:
    assert np.all(tremor["cooperative"] * 10.0 <= tremor["freehand"]), tremor
