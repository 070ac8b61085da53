"""The master loop of one tick: read the device, evaluate the fixtures, add the scaled tip
force, pass the sum through the safety layer and command the device.

Without the operator (the device's operator-present button released: a hand off the handle,
a head off the console) nothing is rendered: the command before safety is zero, and the safety
layer's impulse limit brings the device's force down without a jump."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from compliance import FixtureSet
from haptics.device import HapticDevice
from haptics.safety import SafetyLayer


class MasterLoop:
    """`kept_updated` names the fixtures an updater maintains (e.g. a surface fixture fed by
    the slave's registration): each tick the updater reports in, they are re-armed with their
    configured timeout; when it stalls they expire after that timeout, as the seed intends."""

    def __init__(
        self,
        device: HapticDevice,
        fixtures: FixtureSet,
        safety: SafetyLayer,
        kept_updated: Sequence[str] = (),
    ) -> None:
        self.device, self.fixtures, self.safety = device, fixtures, safety
        self._kept = [fixtures[name] for name in kept_updated]
        self.fixture_wrench = np.zeros(6)
        self.command_before_safety = np.zeros(6)
        self.command_after_safety = np.zeros(6)

    def step(
        self, tick: int, feedback_force: np.ndarray, updater_alive: bool, command_fresh: bool = True
    ) -> np.ndarray:
        """One tick; `feedback_force` is the scaled tip force in the master frame (N)."""
        position, rotation = self.device.measured_cp()
        velocity, angular_velocity = self.device.measured_cv()
        if updater_alive:
            for fixture in self._kept:
                fixture.rearm()
        self.fixture_wrench = self.fixtures.evaluate(position, rotation, velocity, angular_velocity)
        if self.device.buttons().operator_present:
            command = self.fixture_wrench.copy()
            command[:3] += feedback_force
        else:
            command = np.zeros(6)
        self.command_before_safety = command
        self.command_after_safety = self.safety.apply(tick, command, command_fresh, velocity)
        self.device.servo_cf(self.command_after_safety)
        return self.command_after_safety
