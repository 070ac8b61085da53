"""The session's side of the safety layer: every fault kind the slave side and the loop can
show, watched every cycle and made loud (one event at onset, one at recovery, a count in the
summary), and the verdict of the run: the violations `teleop run` exits with code 3 for.

Violations (docs/safety.md): the sensed tip force (filtered) over (1 + margin) f_max for longer
than `VIOLATION_TIME`, a tracking hold, a dead sensor, the measured tip faster than the robot's
speed bound (`OVER_SPEED_FACTOR` x it).
"""

from __future__ import annotations

import math

from core import Episode, EpisodeLog
from scaling import ScalerStatus
from sims.sensor import SensorModel
from teleop.admission import SAFETY_MARGIN, VIOLATION_TIME
from teleop.controller import SolveStatus

_REACTIONS = {
    "tip_sensor_dead": "the slave holds (and the master brakes)",
    "handle_sensor_dead": "the tool holds",
    "tip_sensor_bias": "an injected bias on the tip readings: the limit acts on the biased reading",
    "tip_sensor_saturated": "the reading is clipped at full scale: the limit backs the tip off",
    "handle_sensor_saturated": "the reading is clipped at full scale",
    "force_over_limit": "the limiter backs the tip off",
    "speed_saturation": "the tip twist is scaled down to the robot's speed bound",
    "step_speed_saturation": "the controller's joint step is scaled down to the robot's speed bound",
    "tip_over_speed": "the measured tip moved faster than the robot's speed bound: nothing slowed it",
    "non_finite_slave_command": "the intent is replaced by a hold",
    "non_finite_joint_step": "the joint step is not sent: the slave holds",
    "slave_watchdog": "the slave's controller ran no cycle: its servos hold the last setpoint",
    "controller_relaxed": "hard constraints made soft at a steep cost",
    "controller_held": "the slave holds",
    "tracking_hold": "the slave holds until the next clutch",
}
# Freehand (no robot): only the tip sensor's kinds can happen, and nothing reacts to them.
_FREEHAND = {
    "tip_sensor_dead": "nothing reads the tip in freehand: the hand alone holds the tool",
    "tip_sensor_bias": "an injected bias on the tip readings (nothing acts on them in freehand)",
    "tip_sensor_saturated": "the reading is clipped at full scale",
}
_ERRORS = ("tip_sensor_dead", "handle_sensor_dead", "tracking_hold", "force_over_limit", "tip_over_speed")
# The measured tip may outrun the bound by this factor before it is a fault: the servos track
# the interpolated setpoint with a lag, so a tick's motion can exceed the commanded step a little
# (docs/safety.md, "Faults"); the shipped sessions' tips stay below 0.21 of their bound.
OVER_SPEED_FACTOR = 1.1
SLAVE_WATCHDOG_TICKS = 10  # ticks past its period without a controller cycle (10 ms)


class _Unwatched:
    """A kind a mode does not have: its condition is never true, nothing is recorded."""

    active = False

    def update(self, tick: int, active: bool, value: float = math.nan) -> bool:
        return False


def _kinds(mode: str) -> dict[str, str]:
    """The kinds `mode` watches and the reactions it has to them."""
    if mode == "freehand":
        return dict(_FREEHAND)
    kinds = dict(_REACTIONS)
    if mode == "cooperative":
        kinds.pop("tracking_hold")
        kinds["tip_sensor_dead"] = "the tool holds"
    else:
        kinds.pop("handle_sensor_dead")
        kinds.pop("handle_sensor_saturated")
    return kinds


class Supervisor:
    """Holds the session's `EpisodeLog` (shared with the master's safety layer) and the
    episodes of the kinds above; `f_max` None: no limit to be over.

    `Episode.update` of a condition that is off on an episode that is not open does nothing:
    the every-tick and every-cycle checks below skip the call then (`x or episode.active`), the
    usual case of a run without faults."""

    def __init__(self, f_max: float | None, tick_s: float, mode: str) -> None:
        self.log = EpisodeLog()
        self.tick_s = tick_s
        kinds = _kinds(mode)
        if f_max is None:
            kinds.pop("force_over_limit", None)
        self.episodes = {
            kind: self.log.kind(kind, reaction, "ERROR" if kind in _ERRORS else "WARN")
            for kind, reaction in kinds.items()
        }
        self.threshold = math.inf if f_max is None else (1 + SAFETY_MARGIN) * f_max
        self.f_max = f_max
        self.max_sensed_force = 0.0  # N, filtered
        self.max_tracking_error = 0.0  # m
        none = _Unwatched()  # for the kinds this mode does not have

        def get(kind: str) -> Episode | _Unwatched:
            return self.episodes.get(kind, none)

        self._tip_dead, self._handle_dead = get("tip_sensor_dead"), get("handle_sensor_dead")
        self._tip_bias = get("tip_sensor_bias")
        self._tip_saturated, self._handle_saturated = (
            get("tip_sensor_saturated"),
            get("handle_sensor_saturated"),
        )
        self._over, self._speed = get("force_over_limit"), get("speed_saturation")
        self._step_speed = get("step_speed_saturation")
        self._non_finite = get("non_finite_slave_command")
        self._non_finite_step, self._slave_watchdog = get("non_finite_joint_step"), get("slave_watchdog")
        self._relaxed, self._held = get("controller_relaxed"), get("controller_held")
        self._tracking = get("tracking_hold")
        self._over_speed = get("tip_over_speed")

    def sensed(self, tick: int, status: ScalerStatus, tip: SensorModel) -> None:
        """After the scaler read the tip: a dead or saturated sensor, the force over its limit."""
        fault = status.sensor_fault
        if fault or self._tip_dead.active:
            self._tip_dead.update(tick, fault, status.consecutive_misses)
        clipped = tip.take_clipped()
        if clipped or self._tip_saturated.active:
            self._tip_saturated.update(tick, clipped)
        fx, fy, fz = status.filtered_force
        force = math.sqrt(fx * fx + fy * fy + fz * fz)
        if force > self.max_sensed_force and not fault:
            self.max_sensed_force = force
        over = force > self.threshold and not fault
        if over or self._over.active:
            self._over.update(tick, over, force)

    def read(self, tick: int, misses: int, dead: bool, tip: SensorModel, force: float) -> None:
        """Freehand, at each tip reading (nothing filters it): a dead or saturated sensor, and
        `force` (N), the reading's norm (NaN when missing)."""
        self._tip_dead.update(tick, dead, misses)
        self._tip_saturated.update(tick, tip.take_clipped())
        if force > self.max_sensed_force:  # NaN compares false
            self.max_sensed_force = force

    def biased(self, tick: int, active: bool) -> None:
        """Every tick: whether an injected bias step is on the tip readings (a fault schedule's)."""
        if active or self._tip_bias.active:
            self._tip_bias.update(tick, active)

    def handle(self, tick: int, dead: bool, misses: int, sensor: SensorModel) -> None:
        if dead or self._handle_dead.active:
            self._handle_dead.update(tick, dead, misses)
        clipped = sensor.take_clipped()
        if clipped or self._handle_saturated.active:
            self._handle_saturated.update(tick, clipped)

    def commanded(self, tick: int, status: ScalerStatus) -> None:
        if status.speed_saturated or self._speed.active:
            self._speed.update(tick, status.speed_saturated)
        if status.non_finite or self._non_finite.active:
            self._non_finite.update(tick, status.non_finite)

    def solved(self, tick: int, status: SolveStatus, finite: bool) -> None:
        if status is SolveStatus.OPTIMAL and finite:  # the usual cycle: only an open episode ends
            if self._relaxed.active or self._held.active or self._non_finite_step.active:
                self._relaxed.update(tick, False)
                self._held.update(tick, False)
                self._non_finite_step.update(tick, False)
            return
        self._relaxed.update(tick, status is SolveStatus.RELAXED)
        self._held.update(tick, status is SolveStatus.HELD)
        self._non_finite_step.update(tick, not finite)

    def step_bounded(self, tick: int, cut: bool, speed: float) -> None:
        if cut or self._step_speed.active:
            self._step_speed.update(tick, cut, speed)

    @property
    def over_speed_active(self) -> bool:
        """An over-speed episode is open (the pipeline then reports every tick until it clears)."""
        return self._over_speed.active

    def moved(self, tick: int, over: bool, speed: float) -> None:
        """The measured tip's speed this tick (m/s), `over` the robot's bound x OVER_SPEED_FACTOR."""
        if over or self._over_speed.active:
            self._over_speed.update(tick, over, speed)

    def slave_cycle(self, tick: int, ticks_since: int, period: int) -> None:
        """Every tick: the ticks since the slave's controller last ran, against its period."""
        late = ticks_since > period + SLAVE_WATCHDOG_TICKS
        if late or self._slave_watchdog.active:
            self._slave_watchdog.update(tick, late, ticks_since)

    def tracking(self, tick: int, held: bool, error: float) -> None:
        if held or self._tracking.active:
            self._tracking.update(tick, held, error)
        if error > self.max_tracking_error:
            self.max_tracking_error = error

    def violations(self, end_tick: int) -> list[str]:
        """What made the run unsafe, in words (empty: none)."""
        found = []
        over = self.episodes.get("force_over_limit")
        if over is not None:
            longest = over.longest_until(end_tick)
            if longest * self.tick_s > VIOLATION_TIME:
                found.append(
                    f"sensed tip force over {1 + SAFETY_MARGIN:g} x f_max for {longest * self.tick_s:.3f} s"
                    f" (more than {VIOLATION_TIME:g} s)"
                )
        for kind in ("tracking_hold", "tip_sensor_dead", "handle_sensor_dead", "tip_over_speed"):
            episode = self.episodes.get(kind)
            if episode is not None and episode.onsets:
                found.append(f"{kind} ({episode.onsets} episode{'s' if episode.onsets > 1 else ''})")
        return found
