"""The master loop of one cycle: read the device, evaluate the fixtures, add the scaled tip
force made passive, pass the sum through the safety layer and command the device.

Without the operator (the device's operator-present button released: a hand off the handle,
a head off the console) nothing is rendered: the command before safety is zero, and the safety
layer's impulse limit brings the device's force down without a jump. A fixture whose timeout
runs out is an episode (`fixture_expired:<name>`): one event when it goes silent, one when it is
re-armed."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from compliance import FixtureSet
from haptics.device import HapticDevice
from haptics.passivity import PassivityController
from haptics.safety import SafetyLayer


class MasterLoop:
    """`kept_updated` names the fixtures an updater maintains (e.g. a surface fixture fed by
    the slave's registration): each cycle the updater reports in, they are re-armed with their
    configured timeout; when it stalls they expire after that timeout, as the seed intends.
    `passivity` (optional) watches and damps the force-feedback channel."""

    def __init__(
        self,
        device: HapticDevice,
        fixtures: FixtureSet,
        safety: SafetyLayer,
        kept_updated: Sequence[str] = (),
        passivity: PassivityController | None = None,
    ) -> None:
        self.device, self.fixtures, self.safety = device, fixtures, safety
        self.passivity = passivity
        self._kept = [fixtures[name] for name in kept_updated]
        self._timed = [
            (fixture, safety.log.kind(f"fixture_expired:{fixture.name}", "the fixture renders nothing"))
            for fixture in fixtures
            if fixture.remaining_cycles is not None
        ]
        self.fixture_wrench = np.zeros(6)
        self.feedback_force = np.zeros(3)  # the channel's force, passivity damping included
        self.command_before_safety = np.zeros(6)
        self.command_after_safety = np.zeros(6)

    def step(
        self,
        tick: int,
        feedback_force: np.ndarray,
        updater_alive: bool,
        command_fresh: bool = True,
        brake: bool = False,
    ) -> np.ndarray:
        """One cycle; `feedback_force` is the scaled tip force in the master frame (N),
        `command_fresh` whether it comes from a new slave sample (the watchdog counts stale
        cycles), `brake` a request to render damping only (a dead sensor)."""
        position, rotation = self.device.measured_cp()
        velocity, angular_velocity = self.device.measured_cv()
        if updater_alive:
            for fixture in self._kept:
                fixture.rearm()
        for fixture, expired in self._timed:  # no cycle left: this evaluation renders nothing
            silent = fixture.remaining_cycles == 0
            if silent or expired.active:  # an update that would do nothing is skipped
                expired.update(tick, silent)
        self.fixture_wrench = self.fixtures.evaluate(position, rotation, velocity, angular_velocity)
        present = self.device.buttons().operator_present
        feedback = feedback_force if present else np.zeros(3)
        fx, fy, fz = np.asarray(feedback, dtype=float).tolist()
        finite = math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)
        if self.passivity is not None:
            x, y, z = position.tolist()
            self.passivity.observe(x, y, z)
            # A non-finite force never reaches the observer (it would stay NaN for good): the
            # channel renders nothing this cycle, and the safety layer reports the command.
            channel = (fx, fy, fz) if finite else (0.0, 0.0, 0.0)
            damped = self.passivity.control(*channel, *velocity.tolist())
            if finite:
                feedback = np.array(damped)
                fx, fy, fz = damped
        self.feedback_force = feedback
        if present:  # the fixtures' wrench plus the channel's force, in floats
            wx, wy, wz, tx, ty, tz = self.fixture_wrench.tolist()
            command = np.array((wx + fx, wy + fy, wz + fz, tx, ty, tz))
        else:
            command = np.zeros(6)
        self.command_before_safety = command
        self.command_after_safety = self.safety.apply(tick, command, command_fresh, velocity, brake)
        if self.passivity is not None:  # the observer counts what was rendered
            self.passivity.rendered(self.safety.share)
        self.device.servo_cf(self.command_after_safety)
        return self.command_after_safety

    def step_reference(
        self,
        tick: int,
        feedback_force: np.ndarray,
        updater_alive: bool,
        command_fresh: bool = True,
        brake: bool = False,
    ) -> np.ndarray:
        """`step`'s readable reference: the numpy form it replaced, every fixture's expiry
        updated each cycle and the safety layer's `apply_reference`. Only the body is
        duplicated (the state is this loop's); two loops over equal devices fed the same cycles
        command the same wrenches, bit for bit (tests/test_master_kernels.py)."""
        position, rotation = self.device.measured_cp()
        velocity, angular_velocity = self.device.measured_cv()
        if updater_alive:
            for fixture in self._kept:
                fixture.rearm()
        for fixture, expired in self._timed:
            expired.update(tick, fixture.remaining_cycles == 0)
        self.fixture_wrench = self.fixtures.evaluate(position, rotation, velocity, angular_velocity)
        present = self.device.buttons().operator_present
        feedback = feedback_force if present else np.zeros(3)
        finite = bool(np.isfinite(feedback).all())
        if self.passivity is not None:
            self.passivity.observe(*position.tolist())
            channel = feedback.tolist() if finite else (0.0, 0.0, 0.0)
            damped = np.array(self.passivity.control(*channel, *velocity.tolist()))
            feedback = damped if finite else feedback
        self.feedback_force = feedback
        command = np.zeros(6)
        if present:
            command = self.fixture_wrench.copy()
            command[:3] += feedback
        self.command_before_safety = command
        self.command_after_safety = self.safety.apply_reference(tick, command, command_fresh, velocity, brake)
        if self.passivity is not None:
            self.passivity.rendered(self.safety.share)
        self.device.servo_cf(self.command_after_safety)
        return self.command_after_safety
