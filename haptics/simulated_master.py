"""A simulated 6-DOF master: a rigid handle with mass, inertia and damping, driven by the hand
wrench plus the commanded wrench, inside a spherical workspace bounded by a stiff stop."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from core.checks import bounded
from haptics.device import Buttons, DeviceSpec, OperatingState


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

    def step(self, hand_wrench: np.ndarray) -> None:
        """Advance one `dt` under the hand's wrench (6,) and the current command."""
        d, dt = self.dynamics, self.dt
        command = self.command if self._state is OperatingState.ENABLED else np.zeros(6)
        force = hand_wrench[:3] + command[:3] + self.stop_force() - d.damping * self.velocity
        torque = hand_wrench[3:] + command[3:] - d.angular_damping * self.angular_velocity
        self.velocity = self.velocity + dt / d.mass * force
        self.angular_velocity = self.angular_velocity + dt / d.inertia * torque
        self.position = self.position + dt * self.velocity
        self.rotation = pin.exp3(dt * self.angular_velocity) @ self.rotation
