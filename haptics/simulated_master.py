"""A simulated 6-DOF master: a rigid handle with mass, inertia and damping, driven by the hand
wrench plus the commanded wrench, inside a spherical workspace bounded by a stiff stop."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from core.checks import bounded
from haptics.device import Buttons, DeviceSpec, OperatingState

_ZERO3 = (0.0, 0.0, 0.0)
_ZERO6 = (0.0,) * 6


@dataclass(frozen=True)
class MasterDynamics:
    """mass (kg), inertia (kg m^2, isotropic), damping (N s/m) and angular damping (N m s/rad):
    the device's own feel; the workspace stop is a spring (N/m) and damper (N s/m) beyond the
    spec's workspace radius, as a mechanical end stop is."""

    mass: float = bounded(0.2, low=0.0, strict=True, unit="kg")
    inertia: float = bounded(2e-4, low=0.0, strict=True, unit="kg m^2")
    damping: float = bounded(0.5, low=0.0, unit="N s/m")
    angular_damping: float = bounded(2e-3, low=0.0, unit="N m s/rad")
    stop_stiffness: float = bounded(5000.0, low=0.0, unit="N/m")
    stop_damping: float = bounded(20.0, low=0.0, unit="N s/m")

    def __post_init__(self) -> None:
        for name in ("mass", "inertia", "damping", "angular_damping", "stop_stiffness", "stop_damping"):
            value = getattr(self, name)
            if (
                not isinstance(value, int | float)
                or isinstance(value, bool)
                or not np.isfinite(value)
                or value < 0
            ):
                raise ValueError(f"master.{name}: expected a number >= 0, got {value!r}")
        if self.mass <= 0 or self.inertia <= 0:
            raise ValueError("master.mass and master.inertia: expected numbers > 0")


class SimulatedMaster:
    """Semi-implicit Euler at `dt`: v += dt/m (F_hand + F_cmd + F_stop - b v); p += dt v.
    Commands are applied only while ENABLED (a disabled device renders nothing)."""

    def __init__(
        self,
        spec: DeviceSpec,
        dynamics: MasterDynamics | None = None,
        dt: float = 0.001,
        center: np.ndarray | None = None,
    ) -> None:
        self.spec = spec
        self.dynamics = dynamics or MasterDynamics()
        self.dt = dt
        self.center = np.zeros(3) if center is None else np.asarray(center, dtype=float)
        self._center = tuple(self.center.tolist())
        self.position = self.center.copy()
        self.rotation = np.eye(3)
        self.velocity = np.zeros(3)
        self.angular_velocity = np.zeros(3)
        self.command = np.zeros(6)
        self._state = OperatingState.DISABLED
        self._buttons = Buttons()

    @property
    def operating_state(self) -> OperatingState:
        return self._state

    def enable(self) -> None:
        if self._state is not OperatingState.FAULT:
            self._state = OperatingState.ENABLED

    def disable(self) -> None:
        self._state = OperatingState.DISABLED
        self.command = np.zeros(6)

    def fault(self) -> None:
        self._state = OperatingState.FAULT
        self.command = np.zeros(6)

    def set_buttons(self, buttons: Buttons) -> None:
        self._buttons = buttons

    def buttons(self) -> Buttons:
        return self._buttons

    def measured_cp(self) -> tuple[np.ndarray, np.ndarray]:
        return self.position.copy(), self.rotation.copy()

    def measured_cv(self) -> tuple[np.ndarray, np.ndarray]:
        return self.velocity.copy(), self.angular_velocity.copy()

    def servo_cf(self, wrench: np.ndarray) -> None:
        self.command = np.asarray(wrench, dtype=float).copy()

    def stop_force(self) -> np.ndarray:
        """The workspace end stop's force on the handle (N)."""
        px, py, pz = self.position.tolist()
        return np.array(self._stop_force(px, py, pz, *self.velocity.tolist()))

    def _stop_force(
        self, px: float, py: float, pz: float, vx: float, vy: float, vz: float
    ) -> tuple[float, float, float]:
        """`stop_force` in floats, for position p and velocity v (numpy's per-call cost is most
        of a 3-vector's arithmetic); the same operations in the same order as the array form,
        `stop_force_reference`, so the same bits (tests check it)."""
        cx, cy, cz = self._center
        ox, oy, oz = px - cx, py - cy, pz - cz
        distance = math.sqrt(ox * ox + oy * oy + oz * oz)
        beyond = distance - self.spec.workspace_radius
        if beyond <= 0.0:
            return _ZERO3
        ux, uy, uz = ox / distance, oy / distance, oz / distance
        d = self.dynamics
        push = -(d.stop_stiffness * beyond + d.stop_damping * max(vx * ux + vy * uy + vz * uz, 0.0))
        return push * ux, push * uy, push * uz

    def stop_force_reference(self) -> np.ndarray:
        """The end stop's force written with arrays, for reading (tests check the kernel)."""
        offset = self.position - self.center
        distance = float(np.linalg.norm(offset))
        beyond = distance - self.spec.workspace_radius
        if beyond <= 0.0:
            return np.zeros(3)
        outward = offset / distance
        d = self.dynamics
        return (
            -(d.stop_stiffness * beyond + d.stop_damping * max(float(self.velocity @ outward), 0.0)) * outward
        )

    def step(self, hand_wrench: np.ndarray | Sequence[float]) -> None:
        """Advance one `dt` under the hand's wrench (6,) and the current command; in floats, the
        operations of `step_reference` in its order (the same bits)."""
        d, dt = self.dynamics, self.dt
        hx, hy, hz, htx, hty, htz = np.asarray(hand_wrench, dtype=float).tolist()
        enabled = self._state is OperatingState.ENABLED
        cx, cy, cz, ctx, cty, ctz = self.command.tolist() if enabled else _ZERO6
        px, py, pz = self.position.tolist()
        vx, vy, vz = self.velocity.tolist()
        wx, wy, wz = self.angular_velocity.tolist()
        sx, sy, sz = self._stop_force(px, py, pz, vx, vy, vz)
        b, ab = d.damping, d.angular_damping
        gain, angular_gain = dt / d.mass, dt / d.inertia
        vx += gain * (hx + cx + sx - b * vx)
        vy += gain * (hy + cy + sy - b * vy)
        vz += gain * (hz + cz + sz - b * vz)
        wx += angular_gain * (htx + ctx - ab * wx)
        wy += angular_gain * (hty + cty - ab * wy)
        wz += angular_gain * (htz + ctz - ab * wz)
        self.velocity = np.array((vx, vy, vz))
        self.angular_velocity = np.array((wx, wy, wz))
        self.position = np.array((px + dt * vx, py + dt * vy, pz + dt * vz))
        # exp3(0) is the identity: a handle that does not turn keeps its rotation (a device
        # without torques, the usual case, skips the exponential and the product).
        if wx != 0.0 or wy != 0.0 or wz != 0.0:
            turn = pin.exp3(np.array((dt * wx, dt * wy, dt * wz)))
            self.rotation = np.dot(turn, self.rotation)  # @'s BLAS product, less per-call cost

    def step_reference(self, hand_wrench: np.ndarray) -> None:
        """`step` written with arrays, for reading (tests check the two agree)."""
        d, dt = self.dynamics, self.dt
        command = self.command if self._state is OperatingState.ENABLED else np.zeros(6)
        force = hand_wrench[:3] + command[:3] + self.stop_force_reference() - d.damping * self.velocity
        torque = hand_wrench[3:] + command[3:] - d.angular_damping * self.angular_velocity
        self.velocity = self.velocity + dt / d.mass * force
        self.angular_velocity = self.angular_velocity + dt / d.inertia * torque
        self.position = self.position + dt * self.velocity
        self.rotation = pin.exp3(dt * self.angular_velocity) @ self.rotation
