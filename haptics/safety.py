"""The safety layer every master command passes through, in this order (REFERENCE.md §4):
start-up wait and force ramp, norm-preserving force saturation, velocity brake, watchdog,
force-impulse limit. Each trigger is recorded as a `SafetyEvent` when it starts (one event per
episode, so a saturated second is one event, not a thousand), and counted per tick.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from haptics.device import DeviceSpec


@dataclass(frozen=True)
class SafetyParams:
    """startup_force (N): the command must stay below it for `startup_cycles` cycles before
    any force is rendered (the hand is not yanked when the loop starts), then forces ramp in
    over `ramp_time` s (CHAI3D: 0.2 N, 3 cycles, 2 s). brake_velocity (m/s): above it the
    device only damps, at `brake_damping_share` of its maximum damping. watchdog_cycles: a
    command older than this renders zero. max_force_step (N per cycle): the force-impulse
    limit, the largest change of the rendered force from one cycle to the next."""

    startup_force: float = 0.2
    startup_cycles: int = 3
    ramp_time: float = 2.0
    brake_velocity: float = 1.0
    brake_damping_share: float = 0.9
    watchdog_cycles: int = 10
    max_force_step: float = 0.5

    def __post_init__(self) -> None:
        for name in ("startup_force", "ramp_time", "brake_velocity", "max_force_step"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ValueError(f"safety.{name}: expected a number > 0, got {value!r}")
        for name in ("startup_cycles", "watchdog_cycles"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"safety.{name}: expected an integer >= 1, got {value!r}")
        if not 0 < self.brake_damping_share <= 1:
            raise ValueError("safety.brake_damping_share: expected a number in (0, 1]")


@dataclass(frozen=True)
class SafetyEvent:
    tick: int
    kind: str  # startup_ready | ramp_done | saturation | brake | watchdog | impulse_limit
    value: float  # the quantity that triggered it (N, m/s or cycles)


@dataclass
class SafetyLayer:
    spec: DeviceSpec
    params: SafetyParams = field(default_factory=SafetyParams)
    dt: float = 0.001

    def __post_init__(self) -> None:
        self.events: list[SafetyEvent] = []
        self.counts = {kind: 0 for kind in ("saturation", "brake", "watchdog", "impulse_limit")}
        self._quiet_cycles = 0
        self._ready_tick: int | None = None
        self._ramped = False
        self._stale = 0
        self._previous = np.zeros(6)
        self._active = dict.fromkeys(self.counts, False)

    def _episode(self, tick: int, kind: str, triggered: bool, value: float) -> None:
        if triggered:
            self.counts[kind] += 1
            if not self._active[kind]:
                self.events.append(SafetyEvent(tick, kind, value))
        self._active[kind] = triggered

    def apply(self, tick: int, command: np.ndarray, fresh: bool, velocity: np.ndarray) -> np.ndarray:
        """The wrench to send to the device for this tick."""
        params = self.params
        wrench = np.asarray(command, dtype=float).copy()
        force_norm = float(np.linalg.norm(wrench[:3]))

        # 1. Start-up wait, then a linear ramp.
        if self._ready_tick is None:
            self._quiet_cycles = self._quiet_cycles + 1 if force_norm < params.startup_force else 0
            if self._quiet_cycles > params.startup_cycles:
                self._ready_tick = tick
                self.events.append(SafetyEvent(tick, "startup_ready", force_norm))
            wrench[:] = 0.0
        else:
            share = (tick - self._ready_tick) * self.dt / params.ramp_time
            if share < 1.0:
                wrench *= share
            elif not self._ramped:
                self._ramped = True
                self.events.append(SafetyEvent(tick, "ramp_done", share))

        # 2. Norm-preserving saturation at the device's peak force.
        norm = float(np.linalg.norm(wrench[:3]))
        saturated = norm > self.spec.max_force
        if saturated:
            wrench[:3] *= self.spec.max_force / norm
        self._episode(tick, "saturation", saturated, norm)

        # 3. Velocity brake: too fast, and only damping is rendered.
        speed = float(np.linalg.norm(velocity))
        braking = speed > params.brake_velocity
        if braking:
            wrench[:3] = (
                -params.brake_damping_share * self.spec.max_damping * np.asarray(velocity, dtype=float)
            )
            wrench[3:] = 0.0
        self._episode(tick, "brake", braking, speed)

        # 4. Watchdog: a stale command renders nothing.
        self._stale = 0 if fresh else self._stale + 1
        starved = self._stale > params.watchdog_cycles
        if starved:
            wrench[:] = 0.0
        self._episode(tick, "watchdog", starved, float(self._stale))

        # 5. Force-impulse limit: bounded change per cycle, along the change's own direction.
        change = wrench[:3] - self._previous[:3]
        step = float(np.linalg.norm(change))
        limited = step > params.max_force_step
        if limited:
            wrench[:3] = self._previous[:3] + change * (params.max_force_step / step)
        self._episode(tick, "impulse_limit", limited, step)

        self._previous = wrench.copy()
        return wrench
