"""The device interface, with CRTK names, and device specifications (docs/references.md, "CRTK
names" and "Haptic devices").

A real driver implements `HapticDevice` the same way the simulated master does: poses and
twists in the device's world frame (m, rad, m/s, rad/s), wrenches in N and N m.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np


class OperatingState(Enum):
    DISABLED = "DISABLED"
    ENABLED = "ENABLED"
    PAUSED = "PAUSED"
    FAULT = "FAULT"


@dataclass(frozen=True)
class Buttons:
    clutch: bool = False
    operator_present: bool = True


@dataclass(frozen=True)
class DeviceSpec:
    """max_force (N), max_stiffness at 1 kHz (N/m), max_damping (N s/m), workspace_radius (m)."""

    name: str
    max_force: float
    max_stiffness: float
    max_damping: float
    workspace_radius: float


# CHAI3D device tables and SDK documentation (docs/references.md, "Haptic devices").
DEVICE_SPECS: dict[str, DeviceSpec] = {
    spec.name: spec
    for spec in (
        DeviceSpec("omega.3", 12.0, 5000.0, 30.0, 0.075),
        DeviceSpec("omega.6", 12.0, 5000.0, 30.0, 0.075),
        DeviceSpec("omega.7", 12.0, 5000.0, 30.0, 0.075),
        DeviceSpec("sigma.7", 12.0, 4000.0, 30.0, 0.075),
        DeviceSpec("Touch", 3.3, 400.0, 4.0, 0.075),
        DeviceSpec("Phantom Desktop", 7.9, 1000.0, 5.0, 0.10),
    )
}


def device_spec(name: str) -> DeviceSpec:
    try:
        return DEVICE_SPECS[name]
    except KeyError:
        raise ValueError(f"device: unknown device {name!r}; known: {', '.join(DEVICE_SPECS)}") from None


class HapticDevice(Protocol):
    spec: DeviceSpec

    @property
    def operating_state(self) -> OperatingState: ...

    def enable(self) -> None: ...

    def disable(self) -> None: ...

    def measured_cp(self) -> tuple[np.ndarray, np.ndarray]:
        """Handle pose: position (3,) m and rotation (3, 3)."""
        ...

    def measured_cv(self) -> tuple[np.ndarray, np.ndarray]:
        """Handle twist: linear (3,) m/s and angular (3,) rad/s."""
        ...

    def servo_cf(self, wrench: np.ndarray) -> None:
        """Command the wrench (6,) [N; N m] the device exerts on the hand."""
        ...

    def buttons(self) -> Buttons: ...
