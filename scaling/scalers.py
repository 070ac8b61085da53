"""One object per mode: the full per-tick pipeline filter -> scaling -> limiting.

Both run in the 1 kHz loop: plain-float kernels, no allocation beyond the returned arrays, no
exceptions. A sensor fault holds the tool still (zero velocity, zero feedback): without a tip
reading neither the scaling nor the limit can be honoured.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from scaling.admittance import AdmittanceParams
from scaling.feedback import FeedbackParams, saturation_scale
from scaling.force_filter import FilterParams, TipForceFilter
from scaling.limiting import LimitParams, distribute, limit_axis
from scaling.local_minimization import LateralParams, effective_lateral_gain, lateral_velocity

_ZERO3 = (0.0, 0.0, 0.0)


class ScalerStatus:
    """What a scaler did this tick; overwritten in place every tick (copy what you keep)."""

    __slots__ = (
        "consecutive_misses",
        "feedback_saturated",
        "filtered_force",
        "limit_factors",
        "limited",
        "limits",
        "outliers",
        "sensor_fault",
    )

    def __init__(self) -> None:
        self.filtered_force: tuple[float, float, float] = _ZERO3
        self.limits: tuple[float, float, float] = _ZERO3
        self.limit_factors: tuple[float, float, float] = (1.0, 1.0, 1.0)
        self.limited = False
        self.feedback_saturated = False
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


def _limit(
    velocity: tuple[float, float, float],
    force: list[float],
    intent: tuple[float, float, float],
    limit: LimitParams,
    status: ScalerStatus,
) -> tuple[float, float, float]:
    limits = distribute(*intent, limit.f_max)
    spring = limit.f_spring
    vx, kx = limit_axis(velocity[0], force[0], limits[0], spring)
    vy, ky = limit_axis(velocity[1], force[1], limits[1], spring)
    vz, kz = limit_axis(velocity[2], force[2], limits[2], spring)
    status.limits = limits
    status.limit_factors = (kx, ky, kz)
    status.limited = kx < 1.0 or ky < 1.0 or kz < 1.0
    return vx, vy, vz


class CooperativeScaler:
    """Steady-hand mode: handle wrench and raw tip force in, tool twist [v; omega] out.

    v = alpha (F_h - gamma F_t) (slide 91) with the lateral magnification of local force
    minimization when configured (slides 93, 96-97), then global limiting (slide 93);
    omega = alpha_rotation tau_h (the tip sensor measures force only, so tau_t = 0).
    F_h, tau_h, F_t world frame (N, N m); v in m/s, omega in rad/s.
    """

    def __init__(
        self,
        admittance: AdmittanceParams,
        filter_params: FilterParams,
        limit: LimitParams | None = None,
        lateral: LateralParams | None = None,
    ) -> None:
        self.admittance = admittance
        self.limit = limit
        self.lateral = lateral
        self.filter = TipForceFilter(filter_params)
        self.status = ScalerStatus()
        self._gamma_lateral = (
            effective_lateral_gain(admittance.gamma, lateral) if lateral is not None else admittance.gamma
        )

    def step(
        self, handle_wrench: np.ndarray | Sequence[float], tip_reading: np.ndarray | Sequence[float] | None
    ) -> np.ndarray:
        """The tool twist (6,) for the handle wrench (6 values) and the raw tip reading (3
        values; None or NaN: a missed sample). Arrays or floats (the slave side's tuples)."""
        status = self.status
        force = _filter_tip(self.filter, tip_reading, status)
        if status.sensor_fault:
            return np.zeros(6)
        if isinstance(handle_wrench, np.ndarray):
            handle_wrench = handle_wrench.tolist()
        hx, hy, hz, mx, my, mz = handle_wrench
        a = self.admittance
        velocity = lateral_velocity(
            hx, hy, hz, force[0], force[1], force[2], a.alpha, a.gamma, self._gamma_lateral
        )
        if self.limit is not None:
            velocity = _limit(velocity, force, (hx, hy, hz), self.limit, status)
        k = a.alpha_rotation
        return np.array((velocity[0], velocity[1], velocity[2], k * mx, k * my, k * mz))


class TeleopScaler:
    """Master/slave mode: the commanded slave tip velocity and raw tip force in; the master
    feedback force and the limited slave velocity out.

    F_m = -gamma R_master_slave F_t, norm-saturated at the device's max force; the slave
    velocity is limited by slide 93's law with the commanded velocity as the intent (the master
    does not measure the hand's force). Velocities m/s slave frame, forces N.
    """

    def __init__(
        self, feedback: FeedbackParams, filter_params: FilterParams, limit: LimitParams | None = None
    ) -> None:
        self.feedback = feedback
        self.limit = limit
        self.filter = TipForceFilter(filter_params)
        self.status = ScalerStatus()

    def step(
        self,
        slave_velocity: np.ndarray,
        tip_reading: np.ndarray | Sequence[float] | None,
        master_R_slave: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        status = self.status
        force = _filter_tip(self.filter, tip_reading, status)
        if status.sensor_fault:
            return np.zeros(3), np.zeros(3)
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = master_R_slave.tolist()
        g = -self.feedback.gamma
        fx, fy, fz = force
        mx = g * (r00 * fx + r01 * fy + r02 * fz)
        my = g * (r10 * fx + r11 * fy + r12 * fz)
        mz = g * (r20 * fx + r21 * fy + r22 * fz)
        scale = saturation_scale(mx, my, mz, self.feedback.max_force)
        status.feedback_saturated = scale < 1.0
        velocity = tuple(slave_velocity.tolist())
        if self.limit is not None:
            velocity = _limit(velocity, force, velocity, self.limit, status)
        return np.array((mx * scale, my * scale, mz * scale)), np.array(velocity)
