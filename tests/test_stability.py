"""The stability criterion (scaling/stability.py) against closed forms, and against the simulation
it is meant to predict."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from scaling.force_filter import FilterParams, design_force_filter
from scaling.stability import FilterGains, Impedance, admitted, gain_margin, largest_gain, spectral_radius
from teleop.admission import force_loop
from teleop.session import load_session, run_session

T = 0.001
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    ("g1", "g2"),
    [(0.5, 0.7), (0.7, 0.7), (1.0, 0.49), (1.0, 0.51), (1.9, 0.0), (2.1, 0.0), (0.2, 0.99), (0.2, 1.01)],
)
def test_a_raw_spring_damper_loop_is_stable_as_jury_says(g1: float, g2: float) -> None:
    # F(n+1) = F(n) - g1 F(n) - g2 (F(n) - F(n-1)): stable iff g2 < 1 and g1 + 2 g2 < 2.
    loop = Impedance(stiffness=g1 / T, damping=g2)
    stable = spectral_radius(Impedance(), [(loop, None)], T) < 1.0
    assert stable == (g2 < 1.0 and g1 + 2 * g2 < 2.0)


@pytest.mark.parametrize("g", [0.45, 0.49, 0.51, 0.6])
def test_a_mass_read_as_force_is_stable_below_one_half(g: float) -> None:
    # v(n) = -K m (v(n-1) - v(n-2)) / T: z^2 + g z - g, stable iff g = K m / T < 1/2.
    assert (spectral_radius(Impedance(mass=g * T), [], T) < 1.0) == (g < 0.5)


def test_admission_keeps_a_gain_margin_of_two() -> None:
    fast = FilterGains(*design_force_filter(FilterParams()).gain)
    slab = Impedance(18.9, 0.04, 1e-4)
    gain = largest_gain(Impedance(), [], (slab, fast), T)
    assert admitted(Impedance(), [(slab.times(gain), fast)], T)
    assert not admitted(Impedance(), [(slab.times(gain * 1.001), fast)], T)
    assert gain_margin(Impedance(), [(slab.times(gain), fast)], T) == pytest.approx(2.0, rel=1e-4)
    # A slower loop admits less: the same slab sampled every 10 ms.
    assert largest_gain(Impedance(), [], (slab, fast), T, 10) < gain


def test_the_peel_admittance_goes_unstable_where_the_model_says(tmp_path: Path) -> None:
    # The model admission builds (the hand's 200 N/m and 5 N s/m on the 51 g handle, uForce on
    # the membrane) loses stability at alpha = 0.0091 m/(s N) at 1 kHz (0.0087 with the filters
    # designed for 0.25 mN: designed for the FBG tool's 2 mN axis, uForce's is smoother).
    config = load_session(ROOT / "configs" / "sessions" / "membrane_peel.yaml")
    loop = force_loop(config)

    def radius(alpha: float) -> float:
        trial = dataclasses.replace(loop, alpha=alpha, uforce=alpha * 500.0)
        return spectral_radius(*trial.paths(), T, trial.ticks)

    assert radius(0.0089) < 1.0 < radius(0.0093)

    def jitter(alpha: float) -> float:  # RMS change of the commanded twist per tick, m/s
        admittance = dataclasses.replace(config.scaling.admittance, alpha=alpha)
        changed = dataclasses.replace(
            config, scaling=dataclasses.replace(config.scaling, admittance=admittance)
        )
        record: dict = {}
        # Without the limiter: the loop the model holds, hand and uForce only.
        run_session(
            changed, tmp_path / f"alpha_{alpha}.rrd", duration=3.0, record=record, limit=False, unchecked=True
        )
        twist = record["tool/twist_command"][500:3000, :3]
        return float(np.sqrt(np.mean(np.sum(np.diff(twist, axis=0) ** 2, axis=1))))

    # 10 % below the model's limit the simulation is steady; 20 % above it oscillates (it holds
    # at 0.010, 1.2 mm/s RMS, and oscillates at 0.0109, 93 mm/s: the model errs on the safe side
    # by 10-20 %).
    assert jitter(0.0082) < 0.002
    assert jitter(0.0109) > 0.01
