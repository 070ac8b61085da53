"""One object per mode: filter -> scaling -> the tip twist command, limited and speed-bounded.

Both modes end in the same stage, `_command`: the intent's twist is saturated by norm at the
robot's speed bound, its linear part limited by slide 93's law (`TipForceLimiter`), and the
result saturated again (a back-off adds its own speed). The same law and the same code in
cooperative and teleoperated mode; only the intent differs (docs/safety.md):
- cooperative: the uForce twist alpha (F_h - gamma F_t) of the handle wrench, the handle force
  distributing the limit (slide 93);
- teleoperation: the mapped master twist plus a bounded correction of the pose error
  (`teleop.mapping`), the intent's own velocity distributing the limit.
The tip force is filtered at the sensor's rate: `observe(reading)` takes every reading (each
1 ms tick), and the laws, at their own (master-loop or controller) rates, read the latest
estimate; a slower loop then sees the same estimate noise, not that of a decimated sensor.
Everything runs in the 1 kHz loop: plain-float kernels, no exceptions. A sensor fault holds the
tool still (zero twist, zero feedback): without a tip reading neither the scaling nor the limit
can be honoured. A non-finite intent is never sent on: the command is a hold, flagged in
`status.non_finite`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from scaling.admittance import AdmittanceParams
from scaling.errors import ScalingError
from scaling.feedback import FeedbackParams, saturation_scale
from scaling.force_filter import FEEDBACK_FILTER, FilterParams, TipForceFilter
from scaling.limiting import LimitParams, TipForceLimiter, guard_for
from scaling.local_minimization import LateralParams, effective_lateral_gain, lateral_velocity
from scaling.speed_bound import SpeedBound

_ZERO3 = (0.0, 0.0, 0.0)
_HOLD = (0.0,) * 6
# The intent floors of the limit's distribution (docs/safety.md): 4 SDs of a 5 mN handle
# sensor's noise; 4 times physiological tremor's velocity (20 um RMS at 10 Hz) on the master,
# per unit of the mapping's scale.
HANDLE_INTENT_FLOOR = 0.02  # N
TREMOR_INTENT = 4.0 * 2.0 * math.pi * 10.0 * 20e-6  # m/s of slave intent per unit of scale


class ScalerStatus:
    """What a scaler did this cycle; overwritten in place every cycle (copy what you keep)."""

    __slots__ = (
        "backing_off",
        "consecutive_misses",
        "feedback_saturated",
        "filtered_force",
        "limit_factors",
        "limited",
        "limits",
        "non_finite",
        "outliers",
        "sensor_fault",
        "speed_saturated",
    )

    def __init__(self) -> None:
        self.filtered_force: tuple[float, float, float] = _ZERO3
        self.limits: tuple[float, float, float] = _ZERO3
        self.limit_factors: tuple[float, float, float] = (1.0, 1.0, 1.0)
        self.limited = False
        self.backing_off = False
        self.feedback_saturated = False
        self.speed_saturated = False
        self.non_finite = False
        self.outliers = 0
        self.consecutive_misses = 0
        self.sensor_fault = False


def _filter_tip(
    filter_: TipForceFilter, reading: np.ndarray | Sequence[float] | None, status: ScalerStatus
) -> list[float]:
    force = filter_.step(reading)
    status.filtered_force = (force[0], force[1], force[2])
    status.outliers = filter_.outliers
    status.consecutive_misses = filter_.consecutive_misses
    status.sensor_fault = filter_.sensor_fault
    return force


def _smooth_filter(feedback_filter: FilterParams, filter_params: FilterParams) -> TipForceFilter:
    """The estimate the operator feels, at the rate of the limit's (it takes the same readings)."""
    return TipForceFilter(dataclasses.replace(feedback_filter, rate_hz=filter_params.rate_hz), guard=False)


def _make_limiter(
    limit: LimitParams | None, spring_speed: float | None, filter_: TipForceFilter, intent_floor: float
) -> TipForceLimiter | None:
    if limit is None:
        return None
    floor = limit.intent_floor if limit.intent_floor is not None else intent_floor
    speed = spring_speed if spring_speed is not None else limit.spring_speed
    if speed is None:
        raise ScalingError(
            "spring_speed: expected a speed (m/s); a session resolves it from its force loop (docs/safety.md)"
        )
    sigma = filter_.design.estimate_sigma
    return TipForceLimiter(limit, speed, filter_.noise_floor, floor, guard_for(limit.f_max, sigma))


class _CommandStage:
    """The stage both modes share: intent twist -> speed bound -> limiting -> speed bound."""

    def __init__(
        self, limiter: TipForceLimiter | None, speed: SpeedBound | None, status: ScalerStatus
    ) -> None:
        self.limiter, self.speed, self.status = limiter, speed, status
        self._last = (0.0, 0.0)  # the last command's linear and angular speeds (for the ramp)

    def hold(self) -> tuple[float, ...]:
        """A hold (zero twist) sent instead of a command: the ramp starts again from rest."""
        self._last = (0.0, 0.0)
        return _HOLD

    def command(
        self,
        twist: tuple[float, float, float, float, float, float],
        force: Sequence[float],
        intent: tuple[float, float, float] | None,
        held: Sequence[float],
    ) -> tuple[float, ...]:
        """`force`: the limit's estimate, `held`: the readings its gate holds (N; the
        filter's lists); `intent` distributes the limit, None: the (bounded) velocity itself."""
        status = self.status
        vx, vy, vz, wx, wy, wz = twist
        if not math.isfinite(vx + vy + vz + wx + wy + wz):
            status.non_finite, status.speed_saturated = True, False
            return self.hold()
        status.non_finite = False
        saturated = False
        if self.speed is not None:
            (vx, vy, vz, wx, wy, wz), saturated = self.speed.saturate(vx, vy, vz, wx, wy, wz)
        limiter = self.limiter
        if limiter is not None:
            vx, vy, vz = limiter.limit((vx, vy, vz), force, (vx, vy, vz) if intent is None else intent, held)
            status.limits, status.limit_factors = limiter.limits, limiter.factors
            status.limited, status.backing_off = limiter.limited, limiter.backing_off
            if self.speed is not None and limiter.backing_off:
                (vx, vy, vz, wx, wy, wz), cut = self.speed.saturate(vx, vy, vz, wx, wy, wz)
                saturated = saturated or cut
        if self.speed is not None:
            (vx, vy, vz, wx, wy, wz), cut = self.speed.ramp((vx, vy, vz, wx, wy, wz), *self._last)
            saturated = saturated or cut
            self._last = (math.sqrt(vx * vx + vy * vy + vz * vz), math.sqrt(wx * wx + wy * wy + wz * wz))
        status.speed_saturated = saturated
        return (vx, vy, vz, wx, wy, wz)


class CooperativeScaler:
    """Steady-hand mode: handle wrench and raw tip force in, tool twist [v; omega] out.

    v = alpha (F_h - gamma F_t) (slide 91) with the lateral magnification of local force
    minimization when configured (slides 93, 96-97), F_t the smooth estimate (`feedback_filter`:
    what the operator feels), then the shared command stage (speed bound, global limiting of
    slide 93 on the fast estimate, F_h distributing the limit); omega = 0: the sensors measure
    force only (`AdmittanceParams`). F_h, F_t world frame (N); v in m/s.
    """

    def __init__(
        self,
        admittance: AdmittanceParams,
        filter_params: FilterParams,
        limit: LimitParams | None = None,
        lateral: LateralParams | None = None,
        speed: SpeedBound | None = None,
        spring_speed: float | None = None,
        feedback_filter: FilterParams = FEEDBACK_FILTER,
    ) -> None:
        self.admittance = admittance
        self.limit = limit
        self.lateral = lateral
        self.filter = TipForceFilter(filter_params)
        # uForce scales what the operator feels at the handle: the smooth estimate of the force.
        self.feedback_filter = _smooth_filter(feedback_filter, filter_params)
        self.status = ScalerStatus()
        self.limiter = _make_limiter(limit, spring_speed, self.filter, HANDLE_INTENT_FLOOR)
        self._stage = _CommandStage(self.limiter, speed, self.status)
        self._gamma_lateral = (
            effective_lateral_gain(admittance.gamma, lateral) if lateral is not None else admittance.gamma
        )

    def observe(self, tip_reading: np.ndarray | Sequence[float] | None) -> None:
        """One raw tip reading (3 values; None or NaN: a missed sample) into both filters."""
        _filter_tip(self.filter, tip_reading, self.status)
        self.feedback_filter.step(tip_reading)

    def step(
        self, handle_wrench: np.ndarray | Sequence[float], tip_reading: np.ndarray | Sequence[float] | None
    ) -> np.ndarray:
        """`observe(tip_reading)`, then `scale(handle_wrench)`."""
        self.observe(tip_reading)
        return self.scale(handle_wrench)

    def scale(self, handle_wrench: np.ndarray | Sequence[float], hold: bool = False) -> np.ndarray:
        """The tool twist (6,) for the handle wrench (6 values, arrays or floats: the slave
        side's tuples) and the latest tip-force estimates. `hold`: the operator's intent is
        unknown (a dead handle sensor): no motion but the limit's back-off."""
        return np.array(self.scale_values(handle_wrench, hold))

    def scale_values(
        self, handle_wrench: np.ndarray | Sequence[float], hold: bool = False
    ) -> tuple[float, ...]:
        """`scale` as 6 floats (the loop's form: no array to build and read back)."""
        status = self.status
        if status.sensor_fault:
            status.speed_saturated = status.non_finite = False
            return self._stage.hold()
        if hold:
            return self._stage.command(_HOLD, self.filter.force, _ZERO3, self.filter.held)
        if isinstance(handle_wrench, np.ndarray):
            handle_wrench = handle_wrench.tolist()
        hx, hy, hz = handle_wrench[:3]
        force, a = self.feedback_filter.force, self.admittance
        vx, vy, vz = lateral_velocity(
            hx, hy, hz, force[0], force[1], force[2], a.alpha, a.gamma, self._gamma_lateral
        )
        twist = (vx, vy, vz, 0.0, 0.0, 0.0)
        return self._stage.command(twist, self.filter.force, (hx, hy, hz), self.filter.held)


class TeleopScaler:
    """Master/slave mode, in two halves that run at their own rates:

    - `observe(tip_reading)` (every reading) filters the tip force;
    - `feedback_force(master_R_slave)` (the master loop) returns the feedback force
      F_m = -gamma R_master_slave F_t of the latest smooth estimate (`feedback_filter`),
      norm-saturated at the device's peak;
    - `command(intent_twist)` (every controller cycle): the intent twist, from the latest
      master pose, through the shared command stage with the latest estimate.
    Velocities m/s and rad/s, slave (world) frame; forces N.
    """

    def __init__(
        self,
        feedback: FeedbackParams,
        filter_params: FilterParams,
        limit: LimitParams | None = None,
        speed: SpeedBound | None = None,
        spring_speed: float | None = None,
        feedback_filter: FilterParams = FEEDBACK_FILTER,
        scale: float = 0.2,
    ) -> None:
        """`scale`: the mapping's, which sets the intent floor (the master's tremor, mapped)."""
        self.feedback = feedback
        self.limit = limit
        self.filter = TipForceFilter(filter_params)
        # The operator feels a smoother estimate than the limit acts on (same readings).
        self.feedback_filter = _smooth_filter(feedback_filter, filter_params)
        self.status = ScalerStatus()
        self.limiter = _make_limiter(limit, spring_speed, self.filter, TREMOR_INTENT * scale)
        self._stage = _CommandStage(self.limiter, speed, self.status)
        self._force, self._held = self.filter.force, self.filter.held  # what the limit sees

    def observe(self, tip_reading: np.ndarray | Sequence[float] | None) -> None:
        """One raw tip reading (3 values; None or NaN: a missed sample) into both filters."""
        _filter_tip(self.filter, tip_reading, self.status)
        self.feedback_filter.step(tip_reading)

    def sense(
        self, tip_reading: np.ndarray | Sequence[float] | None, master_R_slave: np.ndarray
    ) -> np.ndarray:
        """`observe(tip_reading)`, then `feedback_force(master_R_slave)`."""
        self.observe(tip_reading)
        return self.feedback_force(master_R_slave)

    def feedback_force(self, master_R_slave: np.ndarray) -> np.ndarray:
        """The feedback force on the master (3,), N, master frame; zero on a sensor fault."""
        status = self.status
        force = self.feedback_filter.force
        if status.sensor_fault:
            status.feedback_saturated = False
            return np.zeros(3)
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = master_R_slave.tolist()
        g = -self.feedback.gamma
        fx, fy, fz = force
        mx = g * (r00 * fx + r01 * fy + r02 * fz)
        my = g * (r10 * fx + r11 * fy + r12 * fz)
        mz = g * (r20 * fx + r21 * fy + r22 * fz)
        scale = saturation_scale(mx, my, mz, self.feedback.max_force)
        status.feedback_saturated = scale < 1.0
        return np.array((mx * scale, my * scale, mz * scale))

    def command(self, intent_twist: Sequence[float]) -> tuple[float, ...]:
        """The slave's tip twist command (6 floats) for the intent twist; a hold on a fault."""
        if self.status.sensor_fault:
            self.status.speed_saturated = self.status.non_finite = False
            return self._stage.hold()
        vx, vy, vz, wx, wy, wz = intent_twist
        return self._stage.command((vx, vy, vz, wx, wy, wz), self._force, None, self._held)
