"""The safety layer every master command passes through, in this order (docs/safety.md):
a non-finite command replaced by zero, start-up wait and force ramp, norm-preserving force
saturation, watchdog, velocity brake (or a brake requested by a fault elsewhere), force-impulse
limit. Each trigger is an episode (`core.EpisodeLog`): one event at onset, one at recovery, and
its cycles counted; the start-up gate that stays closed past `startup_timeout` is one too.
An episode's update with its condition off while it is not open does nothing: `apply` skips
the call then (`condition or episode.active`), a cycle without a trigger's usual case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from core import EpisodeEvent, EpisodeLog
from core.checks import bounded, check_bounds
from haptics.device import DeviceSpec


@dataclass(frozen=True)
class SafetyParams:
    """startup_force (N): the command must stay below it for `startup_cycles` cycles before
    any force is rendered (the hand is not yanked when the loop starts), then forces ramp in
    over `ramp_time` s (CHAI3D: 0.2 N, 3 cycles, 2 s); a gate still closed `startup_timeout` s
    after the first cycle is a fault. brake_velocity (m/s): above it the device only damps, at
    `brake_damping_share` of its maximum damping. watchdog_cycles: a command older than this
    renders zero. max_force_step (N per cycle): the force-impulse limit, the largest change of
    the rendered force from one cycle to the next."""

    startup_force: float = bounded(0.2, low=0.0, strict=True, unit="N")
    startup_cycles: int = bounded(3, low=1, integer=True, unit="master-loop cycles")
    ramp_time: float = bounded(2.0, low=0.0, strict=True, unit="s")
    startup_timeout: float = bounded(1.0, low=0.0, strict=True, unit="s")
    brake_velocity: float = bounded(1.0, low=0.0, strict=True, unit="m/s")
    brake_damping_share: float = bounded(0.9, low=0.0, strict=True, high=1.0)
    watchdog_cycles: int = bounded(10, low=1, integer=True, unit="master-loop cycles")
    max_force_step: float = bounded(0.5, low=0.0, strict=True, unit="N per cycle")

    def __post_init__(self) -> None:
        positive = ("startup_force", "ramp_time", "startup_timeout", "brake_velocity", "max_force_step")
        check_bounds(self, "safety", (*positive, "startup_cycles", "watchdog_cycles", "brake_damping_share"))


_ZERO6 = (0.0,) * 6


def _norm3(values: list[float]) -> float:
    """The norm of the force part of a wrench; numpy's 3-norm, the same bits."""
    x, y, z = values[0], values[1], values[2]
    return math.sqrt(x * x + y * y + z * z)


def _scale3(values: list[float], factor: float) -> None:
    values[0] *= factor
    values[1] *= factor
    values[2] *= factor


_KINDS = {
    "non_finite_master_command": "the master renders zero force",
    "startup_gate": "no force is rendered until the command stays below the start-up force",
    "saturation": "the force is scaled to the device's peak, its direction kept",
    "brake": "the device renders damping only",
    "watchdog": "a stale command: the master renders zero force",
    "impulse_limit": "the force changes by at most max_force_step per cycle",
}


@dataclass
class SafetyLayer:
    spec: DeviceSpec
    params: SafetyParams = field(default_factory=SafetyParams)
    dt: float = 0.001  # s per tick (the ticks `apply` is given)
    log: EpisodeLog = field(default_factory=EpisodeLog)

    def __post_init__(self) -> None:
        self.episodes = {kind: self.log.kind(kind, reaction) for kind, reaction in _KINDS.items()}
        e = self.episodes
        self._non_finite, self._gate, self._saturation = (
            e["non_finite_master_command"],
            e["startup_gate"],
            e["saturation"],
        )
        self._brake, self._watchdog, self._impulse = e["brake"], e["watchdog"], e["impulse_limit"]
        self._quiet_cycles = 0
        self._first_tick: int | None = None
        self._ready_tick: int | None = None
        self._ramped = False
        self._stale = 0
        self._previous = [0.0] * 6  # the last cycle's wrench
        self.share = 0.0  # of the last command, rendered (`_rendered_share`)

    @property
    def counts(self) -> dict[str, int]:
        """Cycles each stage acted in."""
        return {kind: episode.cycles for kind, episode in self.episodes.items()}

    @property
    def events(self) -> list[EpisodeEvent]:
        """The events of this layer's kinds and milestones, in order."""
        own = {*self.episodes, "startup_ready", "ramp_done"}
        return [event for event in self.log.events if event.kind in own]

    def apply(
        self, tick: int, command: np.ndarray, fresh: bool, velocity: np.ndarray, brake: bool = False
    ) -> np.ndarray:
        """The wrench to send to the device for this cycle; `brake` asks for damping only. In
        floats (numpy's per-call cost was most of a 6-vector's stages); the norms are
        sqrt(x^2 + y^2 + z^2), summed in numpy's order (tests compare the two bit for bit)."""
        params = self.params
        asked = np.asarray(command, dtype=float).tolist()
        finite = all(map(math.isfinite, asked))
        if not finite or self._non_finite.active:
            self._non_finite.update(tick, not finite)
        wrench = asked[:] if finite else [0.0] * 6
        self._start_up(tick, wrench)

        norm = _norm3(wrench)
        saturated = norm > self.spec.max_force
        if saturated:
            _scale3(wrench, self.spec.max_force / norm)
        if saturated or self._saturation.active:
            self._saturation.update(tick, saturated, norm)

        self._stale = 0 if fresh else self._stale + 1
        starved = self._stale > params.watchdog_cycles
        if starved:
            wrench[:] = _ZERO6
        if starved or self._watchdog.active:
            self._watchdog.update(tick, starved, float(self._stale))

        # The brake is the device's own damping (Force Dimension's BRAKE mode shorts the
        # motors): it needs no command, so a stale one does not silence it.
        vx, vy, vz = np.asarray(velocity, dtype=float).tolist()
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        braking = speed > params.brake_velocity
        if braking or brake:
            damping = -params.brake_damping_share * self.spec.max_damping
            wrench[:] = (damping * vx, damping * vy, damping * vz, 0.0, 0.0, 0.0)
        if braking or self._brake.active:
            self._brake.update(tick, braking, speed)

        self._limit_impulse(tick, wrench)
        self._previous = wrench
        rendering = finite and not (starved or braking or brake)
        self.share = self._rendered_share(asked, wrench, rendering)
        return np.array(wrench)

    def apply_reference(
        self, tick: int, command: np.ndarray, fresh: bool, velocity: np.ndarray, brake: bool = False
    ) -> np.ndarray:
        """`apply`'s readable reference: the numpy form it replaced, every episode updated each
        cycle. It shares the state handling (`_start_up`, `_rendered_share`, which take an
        array as well as a list), so only this body is duplicated; a fresh layer fed the same
        cycles gives `apply`'s wrenches, shares, events and counts, bit for bit (tests)."""
        params = self.params
        wrench = np.asarray(command, dtype=float).copy()
        finite = bool(np.isfinite(wrench).all())
        self._non_finite.update(tick, not finite)
        if not finite:
            wrench[:] = 0.0
        self._start_up(tick, wrench)
        norm = float(np.linalg.norm(wrench[:3]))
        saturated = norm > self.spec.max_force
        if saturated:
            wrench[:3] *= self.spec.max_force / norm
        self._saturation.update(tick, saturated, norm)
        self._stale = 0 if fresh else self._stale + 1
        starved = self._stale > params.watchdog_cycles
        if starved:
            wrench[:] = 0.0
        self._watchdog.update(tick, starved, float(self._stale))
        speed = float(np.linalg.norm(velocity))
        braking = speed > params.brake_velocity
        if braking or brake:
            damping = -params.brake_damping_share * self.spec.max_damping
            wrench[:3], wrench[3:] = damping * np.asarray(velocity, dtype=float), 0.0
        self._brake.update(tick, braking, speed)
        previous = np.array(self._previous[:3])
        change = wrench[:3] - previous
        step = float(np.linalg.norm(change))
        limited = step > params.max_force_step
        if limited:
            wrench[:3] = previous + change * (params.max_force_step / step)
        self._impulse.update(tick, limited, step)
        self._previous = wrench.tolist()
        self.share = self._rendered_share(command, wrench, finite and not (starved or braking or brake))
        return wrench

    def _limit_impulse(self, tick: int, wrench: list[float]) -> None:
        """The force-impulse limit (in place): the force moves at most max_force_step from the
        last cycle's."""
        (px, py, pz), limit = self._previous[:3], self.params.max_force_step
        cx, cy, cz = wrench[0] - px, wrench[1] - py, wrench[2] - pz
        step = math.sqrt(cx * cx + cy * cy + cz * cz)
        limited = step > limit
        if limited:
            share = limit / step
            wrench[:3] = (px + cx * share, py + cy * share, pz + cz * share)
        if limited or self._impulse.active:
            self._impulse.update(tick, limited, step)

    def _rendered_share(self, command: list[float], wrench: list[float], rendering: bool) -> float:
        """The share (0-1) of the commanded force the device rendered this cycle: the ramp,
        saturation and impulse limit scale it; a zeroed, stale or braked command is not it."""
        if not rendering or self._ready_tick is None:
            return 0.0
        asked = _norm3(command)
        return min(_norm3(wrench) / asked, 1.0) if asked > 0.0 else 1.0

    def _start_up(self, tick: int, wrench: list[float]) -> None:
        """Stage 1: wait for a quiet command, then ramp the force in (in place)."""
        params = self.params
        if self._ready_tick is None:
            if self._first_tick is None:
                self._first_tick = tick
            force_norm = _norm3(wrench)
            self._quiet_cycles = self._quiet_cycles + 1 if force_norm < params.startup_force else 0
            if self._quiet_cycles > params.startup_cycles:
                self._ready_tick = tick
                self.log.note(tick, "startup_ready", "start-up gate open: forces ramp in", force_norm)
            waited = (tick - self._first_tick) * self.dt
            self._gate.update(tick, self._ready_tick is None and waited > params.startup_timeout, force_norm)
            wrench[:] = _ZERO6
            return
        share = (tick - self._ready_tick) * self.dt / params.ramp_time
        if share < 1.0:
            wrench[:] = [value * share for value in wrench]
        elif not self._ramped:
            self._ramped = True
            self.log.note(tick, "ramp_done", "force ramp done", share)
