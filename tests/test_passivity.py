"""Time-domain passivity at the master port (haptics/passivity.py): the observer's energy against
hand-computed work, the controller's damping and its cap, and the teleoperated sessions whose
feedback gain made the master oscillate."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from core.config import Reader
from haptics import PassivityController, PassivityParams
from sims.operator import read_script
from teleop.session import load_session, run_session

ROOT = Path(__file__).resolve().parents[1]
SURFACE = ROOT / "configs" / "sessions" / "surface_following.yaml"


def test_the_observer_integrates_the_work_of_the_held_force() -> None:
    port = PassivityController(PassivityParams(enabled=False), max_damping=4.0, period=0.001)
    port.observe(0.0, 0.0, 0.0)
    port.control(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # 1 N along x is held over the next cycle
    assert port.observe(0.002, 0.0, 0.0) == pytest.approx(-0.002)  # it did 2 mJ of work on the hand
    port.control(0.0, -2.0, 0.0, 0.0, 0.0, 0.0)
    assert port.observe(0.002, 0.001, 0.0) == pytest.approx(-0.002 + 0.002)  # the hand pushed back


def test_a_spring_stores_and_returns_its_energy() -> None:
    # A sampled spring f = -k x: pressing it in absorbs k x^2 / 2, releasing returns it (E -> 0).
    port = PassivityController(PassivityParams(enabled=False), max_damping=4.0, period=0.001)
    k, path = 300.0, np.concatenate((np.linspace(0.0, 0.002, 200), np.linspace(0.002, 0.0, 200)))
    energies = []
    for x in path:
        energies.append(port.observe(x, 0.0, 0.0))
        port.control(-k * x, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert max(energies) == pytest.approx(0.5 * k * 0.002**2, rel=0.02)
    assert abs(energies[-1]) < 0.02 * max(energies)  # the sampling's error, a percent of it


def test_the_controller_damps_what_the_channel_would_generate() -> None:
    port = PassivityController(PassivityParams(), max_damping=4.0, period=0.001)
    port.observe(0.0, 0.0, 0.0)
    port.energy = -1e-6  # the channel has returned 1 uJ more than it took
    fx, _, _ = port.control(0.0, 0.0, 0.0, 0.1, 0.0, 0.0)
    # alpha = -E_pred / (dT v^2) = 1e-6 / (1e-3 * 0.01) = 0.1 N s/m, a damping force -alpha v.
    assert port.damping == pytest.approx(0.1) and fx == pytest.approx(-0.01)
    port.energy = -1.0  # far more than the damping cap can take back in a cycle
    fx, _, _ = port.control(0.5, 0.0, 0.0, 0.1, 0.0, 0.0)
    assert port.damping == pytest.approx(0.9 * 4.0)  # capped at 0.9 of the device's damping
    assert port.scale == 0.0 and fx == 0.0  # and the force that would give more energy is cut


# The scenario these runs were designed on: an open-loop hand with little tremor and no drift,
# its script pressing 0.7 mm into the slab. The shipped session's closed-loop hand presses
# 0.3 mm, where the channel without passivity control oscillates too, but grows more slowly
# (gamma 1000: E down to -3.3 mJ, the swing x 1.19 over 4 s; docs/operator.md).
PRESS = [
    {"hold": 0.3},
    {"move_by": [0.0, 0.0, -0.006], "speed": 0.005},
    {"move_by": [0.02, 0.0, 0.0], "speed": 0.01},
    {"clutch": 0.3},
    {"move_by": [-0.02, 0.0, 0.0], "speed": 0.02},
]
_RUNS: dict[tuple[float, bool], dict] = {}  # a 6 s session per (gamma, passive), run once


def run_gamma(gamma: float, passive: bool, tmp_path: Path) -> dict:
    if (gamma, passive) in _RUNS:
        return _RUNS[gamma, passive]
    config = load_session(SURFACE)
    hand = dataclasses.replace(config.hand, correction_gain=0.0, tremor_amplitude=2e-5, drift_sigma=0.0)
    config = dataclasses.replace(
        config,
        hand=hand,
        script=read_script(Reader(str(SURFACE)), PRESS),
        scaling=dataclasses.replace(
            config.scaling, feedback=dataclasses.replace(config.scaling.feedback, gamma=gamma)
        ),
        teleop=dataclasses.replace(config.teleop, passivity=PassivityParams(enabled=passive)),
    )
    record: dict = {}
    run_session(config, tmp_path / f"gamma_{gamma:g}_{passive}.rrd", duration=6.0, record=record)
    _RUNS[gamma, passive] = record
    return record


EPSILON = 1e-3  # J: what the observer's one-cycle prediction may miss (measured: 0.03-0.26 mJ)


def swing(record: dict, second: int) -> float:
    """The master command's peak to peak (N, z) in that second."""
    return float(np.ptp(record["master/command_after_safety"][second * 1000 : (second + 1) * 1000, 2]))


@pytest.mark.parametrize("gamma", [1000.0, 2000.0])
def test_high_feedback_gains_stay_bounded_and_passive_with_the_controller(
    tmp_path: Path, gamma: float
) -> None:
    on, off = run_gamma(gamma, True, tmp_path), run_gamma(gamma, False, tmp_path)
    # Without the controller the channel generates energy, beyond what the prediction misses.
    assert off["master/passivity_energy"][:, 0].min() < -EPSILON
    # With it, E stays above -epsilon and the oscillation does not grow.
    assert on["master/passivity_energy"][:, 0].min() > -EPSILON
    assert swing(on, 5) <= 1.1 * swing(on, 1)
    assert on["master/passivity_damping"][:, 0].max() <= 0.9 * 4.0 + 1e-12  # within the Touch's cap


def test_without_the_controller_gamma_2000_oscillates_and_grows(tmp_path: Path) -> None:
    # At gamma 2000 the channel generates tens of mJ and the oscillation doubles in 4 s. At 1000
    # it is marginal: whether it grows within the run depends on the noise's realization (with
    # the sensor corrupted in world axes: E -7.9 mJ, x1.44 from second 1 to 5; in the arm's tool
    # axes, the same statistics: E -4.0 mJ, x0.62), so only its energy is asserted above.
    off = run_gamma(2000.0, False, tmp_path)
    assert off["master/passivity_energy"][:, 0].min() < -50 * EPSILON
    assert swing(off, 5) > 1.3 * swing(off, 1)
