"""The compliance virtual fixture of seed slides 103-104, with dVRK's damping and deadband."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from compliance.base import Fixture
from compliance.errors import ActiveGainError, FixtureError
from compliance.gains import SignedGains, as_vector3
from core.so3 import check_rotation, log3_many

_IDENTITY = np.eye(3)


def _axis_law(
    error: float,
    rate: float,
    deadband: float,
    g_neg: float,
    k_neg: float,
    b_neg: float,
    g_pos: float,
    k_pos: float,
    b_pos: float,
) -> float:
    # Slide 104: the sign of the raw error picks the gain set; the deadband (dVRK) then shrinks
    # the error toward zero without moving the switching point.
    if error <= 0.0:
        if deadband:
            error = min(error + deadband, 0.0)
        return g_neg + k_neg * error + b_neg * rate
    if deadband:
        error = max(error - deadband, 0.0)
    return g_pos + k_pos * error + b_pos * rate


def axis_law_many(
    error: np.ndarray,
    rate: np.ndarray,
    deadband: np.ndarray,
    negative: tuple[np.ndarray, np.ndarray, np.ndarray],
    positive: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> np.ndarray:
    """`_axis_law` over (N, k) arrays; gain triples are (bias, stiffness, damping), each (k,)."""
    g_neg, k_neg, b_neg = negative
    g_pos, k_pos, b_pos = positive
    is_positive = error > 0.0
    if np.any(deadband):
        error = np.where(is_positive, np.maximum(error - deadband, 0.0), np.minimum(error + deadband, 0.0))
    # Same rounding as the scalar law: (g + k e) + b v, and IEEE addition commutes.
    wrench = np.where(is_positive, k_pos, k_neg)
    wrench *= error
    wrench += np.where(is_positive, g_pos, g_neg)
    damping = np.where(is_positive, b_pos, b_neg)
    damping *= rate
    wrench += damping
    return wrench


def check_passive(gains: SignedGains, what: str, allow_active: bool) -> None:
    """Reject a positive stiffness or damping: it would push the hand away / inject energy."""
    if not allow_active and gains.max() > 0.0:
        raise ActiveGainError(
            f"{what}: positive gains inject energy (seed convention: a restoring spring or a "
            f"damper is negative); got negative={gains.negative.tolist()}, "
            f"positive={gains.positive.tolist()}; set allow_active to accept them"
        )


class ComplianceFixture(Fixture):
    """Seed slide 104, per axis, in a position frame F_c = [R_c, p_c] and orientation frame R_o.

    q = R_c^T (p - p_c), v = R_c^T p_dot; per axis h_i = g_i + k_i q_i + b_i v_i with the (-)
    gains where q_i <= 0 and the (+) gains otherwise; f = R_c h (N).
    theta = log3(R_o^T R) (Rodrigues vector, rad), omega_o = R_o^T omega; per axis
    psi_i = tau_i + k_o,i theta_i + b_o,i omega_o,i; tau = R_o psi (N m).
    Orientation damping b_o and the deadbands are dVRK's additions (docs/references.md, "dVRK
    compliance fixtures") and default to zero. omega_o is d(theta)/dt to first order in theta,
    which is what a damper needs.
    Gains are signed: negative stiffness and damping are passive; positive ones raise
    `ActiveGainError` unless `allow_active`.
    """

    def __init__(
        self,
        name: str,
        *,
        position_rotation: np.ndarray = _IDENTITY,
        position_origin: object = (0.0, 0.0, 0.0),
        orientation_rotation: np.ndarray = _IDENTITY,
        stiffness: SignedGains | None = None,
        damping: SignedGains | None = None,
        bias: SignedGains | None = None,
        deadband: object = (0.0, 0.0, 0.0),
        orientation_stiffness: SignedGains | None = None,
        orientation_damping: SignedGains | None = None,
        torque_bias: SignedGains | None = None,
        orientation_deadband: object = (0.0, 0.0, 0.0),
        timeout_cycles: int | None = None,
        allow_active: bool = False,
    ) -> None:
        super().__init__(name, timeout_cycles)
        zero = SignedGains.zero()
        self.stiffness = stiffness or zero
        self.damping = damping or zero
        self.bias = bias or zero
        self.orientation_stiffness = orientation_stiffness or zero
        self.orientation_damping = orientation_damping or zero
        self.torque_bias = torque_bias or zero
        self.deadband = as_vector3(deadband, "deadband")
        self.orientation_deadband = as_vector3(orientation_deadband, "orientation_deadband")
        for what, band in (("deadband", self.deadband), ("orientation_deadband", self.orientation_deadband)):
            if np.any(band < 0.0):
                raise FixtureError(f"{what}: expected values >= 0, got {band.tolist()}")
        self.allow_active = bool(allow_active)
        check_passive(self.stiffness, "stiffness", self.allow_active)
        check_passive(self.damping, "damping", self.allow_active)
        check_passive(self.orientation_stiffness, "orientation_stiffness", self.allow_active)
        check_passive(self.orientation_damping, "orientation_damping", self.allow_active)

        # The per-axis laws read plain floats: numpy's per-call overhead on 3-vectors costs more
        # than the arithmetic, and this runs in the 1 kHz master loop.
        self._position_laws = self._pack(self.stiffness, self.damping, self.bias, self.deadband)
        self._orientation_laws = self._pack(
            self.orientation_stiffness,
            self.orientation_damping,
            self.torque_bias,
            self.orientation_deadband,
        )
        self.has_orientation = not (
            self.orientation_stiffness.is_zero()
            and self.orientation_damping.is_zero()
            and self.torque_bias.is_zero()
        )
        self._gains6 = self._stack6()
        self.set_position_frame(position_rotation, position_origin)
        self.set_orientation_frame(orientation_rotation)

    @staticmethod
    def _pack(
        stiffness: SignedGains, damping: SignedGains, bias: SignedGains, deadband: np.ndarray
    ) -> tuple[tuple[float, ...], ...]:
        return tuple(
            (
                float(deadband[i]),
                float(bias.negative[i]),
                float(stiffness.negative[i]),
                float(damping.negative[i]),
                float(bias.positive[i]),
                float(stiffness.positive[i]),
                float(damping.positive[i]),
            )
            for i in range(3)
        )

    def _stack6(self) -> dict[str, np.ndarray]:
        def six(position: np.ndarray, orientation: np.ndarray) -> np.ndarray:
            return np.concatenate((position, orientation))

        return {
            "deadband": six(self.deadband, self.orientation_deadband),
            "g_neg": six(self.bias.negative, self.torque_bias.negative),
            "k_neg": six(self.stiffness.negative, self.orientation_stiffness.negative),
            "b_neg": six(self.damping.negative, self.orientation_damping.negative),
            "g_pos": six(self.bias.positive, self.torque_bias.positive),
            "k_pos": six(self.stiffness.positive, self.orientation_stiffness.positive),
            "b_pos": six(self.damping.positive, self.orientation_damping.positive),
        }

    def set_position_frame(self, rotation: np.ndarray, origin: object) -> None:
        """Move the position compliance frame F_c = [R_c, p_c] (world); used by moving fixtures."""
        self.world_R_position = check_rotation(rotation, "position_frame.rotation")
        self.world_p_position = as_vector3(origin, "position_frame.translation")
        self._rc_rows = tuple(tuple(row) for row in self.world_R_position.tolist())
        self._pc = tuple(self.world_p_position.tolist())

    def set_position_frame_unchecked(self, rotation_rows: tuple, origin: tuple) -> None:
        """Fast frame update for fixtures that build a valid frame themselves every cycle."""
        self._rc_rows = rotation_rows
        self._pc = origin

    def set_orientation_frame(self, rotation: np.ndarray) -> None:
        self.world_R_orientation = check_rotation(rotation, "orientation_frame.rotation")
        self._ro_transpose = np.ascontiguousarray(self.world_R_orientation.T)
        self._ro_rows = tuple(tuple(row) for row in self.world_R_orientation.tolist())

    def _wrench(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        velocity: np.ndarray,
        angular_velocity: np.ndarray,
    ) -> np.ndarray:
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = self._rc_rows
        cx, cy, cz = self._pc
        px, py, pz = position.tolist()
        vx, vy, vz = velocity.tolist()
        dx, dy, dz = px - cx, py - cy, pz - cz
        # q = R_c^T (p - p_c), v = R_c^T p_dot: column i of R_c dotted with the vector.
        laws = self._position_laws
        hx = _axis_law(r00 * dx + r10 * dy + r20 * dz, r00 * vx + r10 * vy + r20 * vz, *laws[0])
        hy = _axis_law(r01 * dx + r11 * dy + r21 * dz, r01 * vx + r11 * vy + r21 * vz, *laws[1])
        hz = _axis_law(r02 * dx + r12 * dy + r22 * dz, r02 * vx + r12 * vy + r22 * vz, *laws[2])
        fx = r00 * hx + r01 * hy + r02 * hz
        fy = r10 * hx + r11 * hy + r12 * hz
        fz = r20 * hx + r21 * hy + r22 * hz
        if not self.has_orientation:
            return np.array((fx, fy, fz, 0.0, 0.0, 0.0))

        tx, ty, tz = pin.log3(np.dot(self._ro_transpose, rotation)).tolist()
        wx, wy, wz = angular_velocity.tolist()
        (o00, o01, o02), (o10, o11, o12), (o20, o21, o22) = self._ro_rows
        laws = self._orientation_laws
        sx = _axis_law(tx, o00 * wx + o10 * wy + o20 * wz, *laws[0])
        sy = _axis_law(ty, o01 * wx + o11 * wy + o21 * wz, *laws[1])
        sz = _axis_law(tz, o02 * wx + o12 * wy + o22 * wz, *laws[2])
        return np.array(
            (
                fx,
                fy,
                fz,
                o00 * sx + o01 * sy + o02 * sz,
                o10 * sx + o11 * sy + o12 * sz,
                o20 * sx + o21 * sy + o22 * sz,
            )
        )

    def _wrench_many(
        self,
        positions: np.ndarray,
        rotations: np.ndarray,
        velocities: np.ndarray,
        angular_velocities: np.ndarray,
    ) -> np.ndarray:
        return self.wrench_in_frames(
            self.world_R_position, self.world_p_position, positions, rotations, velocities, angular_velocities
        )

    def wrench_in_frames(
        self,
        world_R_position: np.ndarray,
        world_p_position: np.ndarray,
        positions: np.ndarray,
        rotations: np.ndarray,
        velocities: np.ndarray,
        angular_velocities: np.ndarray,
    ) -> np.ndarray:
        """Batched law with a position frame that is either shared ((3,3), (3,)) or per pose
        ((N,3,3), (N,3)); the orientation frame is this fixture's. Ignores the timeout."""
        count = positions.shape[0]
        width = 6 if self.has_orientation else 3
        error = np.empty((count, width))
        rate = np.empty((count, width))
        if world_R_position.ndim == 2:
            error[:, :3] = (positions - world_p_position) @ world_R_position
            rate[:, :3] = velocities @ world_R_position
        else:
            error[:, :3] = np.einsum("nji,nj->ni", world_R_position, positions - world_p_position)
            rate[:, :3] = np.einsum("nji,nj->ni", world_R_position, velocities)
        if self.has_orientation:
            error[:, 3:] = log3_many(np.matmul(self._ro_transpose, rotations))
            rate[:, 3:] = angular_velocities @ self.world_R_orientation
        g = self._gains6
        columns = slice(0, 6) if self.has_orientation else slice(0, 3)
        h = axis_law_many(
            error[:, columns],
            rate[:, columns],
            g["deadband"][columns],
            (g["g_neg"][columns], g["k_neg"][columns], g["b_neg"][columns]),
            (g["g_pos"][columns], g["k_pos"][columns], g["b_pos"][columns]),
        )
        wrenches = np.empty((count, 6))
        if world_R_position.ndim == 2:
            wrenches[:, :3] = h[:, :3] @ world_R_position.T
        else:
            wrenches[:, :3] = np.einsum("nij,nj->ni", world_R_position, h[:, :3])
        if self.has_orientation:
            wrenches[:, 3:] = h[:, 3:] @ self.world_R_orientation.T
        else:
            wrenches[:, 3:] = 0.0
        return wrenches
