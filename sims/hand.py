"""The parameters of the simulated hand (`operator.hand`), each default with its source in
docs/operator.md ("Defaults"), and the bounds of what a script may ask of it."""

from __future__ import annotations

from dataclasses import dataclass

from core.checks import bounded, check_bounds
from sims.errors import SimError

# What a script may ask of a hand (docs/safety.md, "Input bounds"): farther, faster, longer or
# harder than this is a typo, not an experiment, and the trajectory generator fails on it.
REACH_M = 2.0  # any coordinate or displacement (m)
SPEED_M_S = 10.0  # a move's speed (m/s)
SEGMENT_S = 86400.0  # a segment's duration (s)
PUSH_N = 100.0  # a push's force per axis (N)
DRIFT_CORNER_HZ = 2.0  # drift lies below it (docs/operator.md, "Drift"): tau >= 1 / (2 pi 2 Hz)


@dataclass(frozen=True)
class HandParams:
    """The hand holding the handle (docs/operator.md has each default's source):

    - stiffness (N/m), damping (N s/m): the impedance pulling the handle toward the hand's point;
    - force_ceiling (N): the largest force the hand puts on the handle (norm); a larger one is
      cut to it, and every tick it binds is counted;
    - tremor_amplitude (m, RMS per axis) of the 8-12 Hz tremor;
    - drift_sigma (m, stationary SD per axis) and drift_time_constant (s) of the drift;
    - visual_delay (s): the tip is seen that late; reaction_delay (s): the plan reaches the
      hand that late;
    - correction_gain (1/s), correction_speed (m/s): the seen error corrected at gain x error,
      at most that fast;
    - speed_accuracy (on/off), accuracy (m): progress slows as 1 / (1 + seen error / accuracy);
    - speed_factor: the subject's speed, times every scripted speed (at most max_velocity);
    - max_velocity (m/s), max_acceleration (m/s^2), max_jerk (m/s^3) of the planned motion."""

    stiffness: float = bounded(200.0, low=0.0, high=1e4, unit="N/m")
    damping: float = bounded(5.0, low=0.0, high=1e3, unit="N s/m")
    force_ceiling: float = bounded(3.0, low=0.0, strict=True, high=PUSH_N, unit="N")
    tremor_amplitude: float = bounded(1e-4, low=0.0, high=1e-3, unit="m")
    drift_sigma: float = bounded(5e-4, low=0.0, high=1e-2, unit="m")
    drift_time_constant: float = bounded(
        1.0, low=1.0 / (6.283185307179586 * DRIFT_CORNER_HZ), high=1e3, unit="s"
    )
    visual_delay: float = bounded(0.15, low=0.0, high=2.0, unit="s")
    reaction_delay: float = bounded(0.05, low=0.0, high=2.0, unit="s")
    correction_gain: float = bounded(0.5, low=0.0, high=100.0, unit="1/s")
    correction_speed: float = bounded(0.002, low=0.0, high=SPEED_M_S, unit="m/s")
    speed_accuracy: bool = True
    accuracy: float = bounded(0.001, low=0.0, strict=True, high=REACH_M, unit="m")
    speed_factor: float = bounded(1.0, low=0.0, strict=True, high=10.0)
    max_velocity: float = bounded(0.005, low=0.0, strict=True, high=SPEED_M_S, unit="m/s")
    max_acceleration: float = bounded(0.05, low=0.0, strict=True, high=1e3, unit="m/s^2")
    max_jerk: float = bounded(1.0, low=0.0, strict=True, high=1e6, unit="m/s^3")

    def __post_init__(self) -> None:
        # Upper bounds an order of magnitude past any human hand (docs/safety.md, "Input
        # bounds"): beyond them a number is a typo, and 1e308 N/m overflows the spring to NaN.
        check_bounds(self, "operator.hand", error=SimError)

    def speed(self, scripted: float | None) -> float:
        """The planned speed (m/s) of a segment written with `scripted` (None: max_velocity):
        times the subject's speed_factor, at most max_velocity."""
        base = self.max_velocity if scripted is None else scripted
        return min(base * self.speed_factor, self.max_velocity)
