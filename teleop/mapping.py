"""Master -> slave motion mapping (dVRK conventions, docs/safety.md) and the operator's intent.

Translation is relative and scaled (default 0.2); rotation is absolute with an offset captured
at engage, so the tool keeps the orientation it had. The start poses are re-captured at every
engage (after a clutch, a hold or a fault): the slave command never jumps.

The mapping is a small state machine:
    CLUTCHED --release the clutch (engage: start poses captured)--> ENGAGED
    ENGAGED  --press the clutch--> CLUTCHED
    ENGAGED  --tracking error past its bound--> HELD   (the slave holds; dVRK stops teleoperation)
    HELD     --press the clutch--> CLUTCHED            (and the next release re-anchors)

The intent sent to the slave every controller cycle is a velocity, recomputed from the latest
master pose (never a position step re-applied between cycles):
    v = s v_master + sat(k_c (p_desired - p_tip), v_c)
    w = w_master   + sat(k_c log3(R_desired R_tip^T), w_c)
the mapped master twist plus a correction of the pose error at rate k_c, saturated by norm at
v_c and w_c. Outside ENGAGED the intent is zero: the slave holds. Cooperative mode does not use
this: there the handle wrench drives the tool through uForce admittance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
import pinocchio as pin

from core.checks import bounded, check_bounds
from scaling.errors import ScalingError
from scaling.feedback import saturation_scale

_HOLD = (0.0,) * 6


class MappingState(Enum):
    CLUTCHED = "clutched"
    ENGAGED = "engaged"
    HELD = "held"


@dataclass(frozen=True)
class MappingParams:
    """scale: master -> slave translation; correction_rate k_c (1/s) and its saturations
    correction_speed (m/s) and correction_angular_speed (rad/s); tracking_error_limit (m) and
    orientation_error_limit (rad): past either the slave holds until the next clutch
    (defaults and sources: docs/safety.md)."""

    scale: float = bounded(0.2, low=0.0, strict=True, unit="slave m per master m")
    correction_rate: float = bounded(20.0, low=0.0, strict=True, unit="1/s")
    correction_speed: float = bounded(0.005, low=0.0, strict=True, unit="m/s")
    correction_angular_speed: float = bounded(0.5, low=0.0, strict=True, unit="rad/s")
    tracking_error_limit: float = bounded(0.005, low=0.0, strict=True, unit="m")
    orientation_error_limit: float = bounded(0.5, low=0.0, strict=True, unit="rad")

    def __post_init__(self) -> None:
        check_bounds(self, "mapping", error=ScalingError)


class TeleopMapping:
    def __init__(self, scale: float | MappingParams = 0.2, lock_rotation: bool = False) -> None:
        """`lock_rotation`: the slave keeps its orientation whatever the master's (a
        translation-only mapping)."""
        self.params = scale if isinstance(scale, MappingParams) else MappingParams(scale=scale)
        self.scale = self.params.scale
        self.lock_rotation = lock_rotation
        self.state = MappingState.CLUTCHED
        self._master_start = np.zeros(3)
        self._slave_start = np.zeros(3)
        self._starts = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # slave's, master's: floats for the loop
        self._offset = np.eye(3)
        self._rotation_seen = b""  # the master rotation whose product `desired_rotation` holds
        self.desired_position = np.zeros(3)
        self.desired_rotation = np.eye(3)
        self.position_error = 0.0  # m, |p_desired - p_tip| at the last intent
        self.orientation_error = 0.0  # rad

    @property
    def engaged(self) -> bool:
        return self.state is MappingState.ENGAGED

    def engage(
        self,
        master_position: np.ndarray,
        master_rotation: np.ndarray,
        slave_position: np.ndarray,
        slave_rotation: np.ndarray,
    ) -> None:
        """Capture the start poses; from here the slave follows the master's motion."""
        self._master_start = master_position.copy()
        self._slave_start = slave_position.copy()
        self._starts = (tuple(self._slave_start.tolist()), tuple(self._master_start.tolist()))
        self._offset = master_rotation.T @ slave_rotation  # slave = master @ offset at engage
        self._rotation_seen = b""  # the master rotation of the last product (a new offset: none)
        self.desired_position, self.desired_rotation = slave_position.copy(), slave_rotation.copy()
        self.position_error = self.orientation_error = 0.0
        self.state = MappingState.ENGAGED

    def disengage(self) -> None:
        """Clutch in: the slave holds its last desired pose until the next engage."""
        self.state = MappingState.CLUTCHED

    def hold(self) -> None:
        """The tracking bound was crossed: the slave holds until the next clutch."""
        self.state = MappingState.HELD

    def desired(
        self, master_position: np.ndarray, master_rotation: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The slave's desired tip pose (world); the held pose unless engaged."""
        if self.state is MappingState.ENGAGED:
            # p_s0 + s (p_m - p_m0) in floats: numpy's elementwise operations, in its order.
            (mx, my, mz), s = master_position.tolist(), self.scale
            (sx, sy, sz), (m0x, m0y, m0z) = self._starts
            self.desired_position = np.array((sx + s * (mx - m0x), sy + s * (my - m0y), sz + s * (mz - m0z)))
            if not self.lock_rotation:
                # The product only changes with the master's rotation (bits compared: a still
                # handle, the usual case, keeps the last product).
                rotation = master_rotation.tobytes()
                if rotation != self._rotation_seen:
                    self.desired_rotation = np.dot(master_rotation, self._offset)
                    self._rotation_seen = rotation
        return self.desired_position, self.desired_rotation

    def desired_reference(
        self, master_position: np.ndarray, master_rotation: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """`desired`'s readable reference: the numpy form it replaced, the product taken every
        cycle; a mapping fed the same calls gives `desired`'s poses bit for bit (tests)."""
        if self.state is MappingState.ENGAGED:
            self.desired_position = self._slave_start + self.scale * (master_position - self._master_start)
            if not self.lock_rotation:
                self.desired_rotation = master_rotation @ self._offset
        return self.desired_position, self.desired_rotation

    def slave_in_master(self, slave_position: tuple[float, float, float]) -> tuple[float, float, float]:
        """The slave tip's position (world, m) mapped back into the master frame (m): the master
        position that would ask for it, p_m0 + (p_s - p_s0) / s, with the start poses of the last
        engage. Comparing it with the master's position shows the tracking in the hand's frame."""
        (sx, sy, sz), ((s0x, s0y, s0z), (m0x, m0y, m0z)) = slave_position, self._starts
        inverse = 1.0 / self.scale
        return (m0x + (sx - s0x) * inverse, m0y + (sy - s0y) * inverse, m0z + (sz - s0z) * inverse)

    def intent(
        self,
        master_velocity: np.ndarray,
        master_angular_velocity: np.ndarray,
        tip_position: np.ndarray,
        tip_rotation: np.ndarray,
    ) -> tuple[float, ...]:
        """The tip twist the operator intends (m/s, rad/s, world), from the desired pose of the
        last `desired()` call; it also measures the tracking error, and holds past its bound."""
        if self.state is not MappingState.ENGAGED:
            return _HOLD
        p = self.params
        (dx, dy, dz), (tx, ty, tz) = self.desired_position.tolist(), tip_position.tolist()
        ex, ey, ez = dx - tx, dy - ty, dz - tz
        # np.dot: the same BLAS product as @ (the same bits) at less per-call cost.
        rx, ry, rz = pin.log3(np.dot(self.desired_rotation, tip_rotation.T)).tolist()
        self.position_error = math.sqrt(ex * ex + ey * ey + ez * ez)
        self.orientation_error = math.sqrt(rx * rx + ry * ry + rz * rz)
        if self.position_error > p.tracking_error_limit or self.orientation_error > p.orientation_error_limit:
            self.hold()
            return _HOLD
        k = p.correction_rate
        linear = k * saturation_scale(ex, ey, ez, p.correction_speed / k)
        angular = k * saturation_scale(rx, ry, rz, p.correction_angular_speed / k)
        cx, cy, cz = linear * ex, linear * ey, linear * ez
        ax, ay, az = angular * rx, angular * ry, angular * rz
        s = self.scale
        vx, vy, vz = master_velocity.tolist()
        wx, wy, wz = (0.0, 0.0, 0.0) if self.lock_rotation else master_angular_velocity.tolist()
        return (s * vx + cx, s * vy + cy, s * vz + cz, wx + ax, wy + ay, wz + az)
