"""A scripted operator: jerk-limited hand targets (ruckig), a hand impedance, tremor, delay.

The hand pulls the handle it holds toward its target with a spring and damper, so forces the
device or robot renders push the hand off its intent as a real hand would be. Targets come
from a script of segments chained state to state with ruckig (intermediate waypoints need the
cloud API: docs/references.md, "Libraries"). Physiological tremor is band-limited to 8-12 Hz (a sum of seeded
sinusoids in the band); the reaction delay shifts the target by a fixed number of ticks.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from ruckig import InputParameter, OutputParameter, Result, Ruckig

from core import schema as js
from core.checks import bounded, check_bounds
from core.config import Kinds, Reader
from sims.errors import SimError

Vec3 = tuple[float, float, float]
_NO_WRENCH = (0.0,) * 6


# What a script may ask of a hand (docs/safety.md, "Input bounds"): farther, faster, longer or
# harder than this is a typo, not an experiment, and the trajectory generator fails on it.
REACH_M = 2.0  # any coordinate or displacement (m)
SPEED_M_S = 10.0  # a move's speed (m/s)
SEGMENT_S = 86400.0  # a segment's duration (s)
PUSH_N = 100.0  # a push's force per axis (N)


@dataclass(frozen=True)
class HandParams:
    """stiffness (N/m) and damping (N s/m) of the hand holding the handle; tremor_amplitude (m,
    per axis, RMS) in the 8-12 Hz band; reaction_delay (s); jerk-limited target motion:
    max_velocity (m/s), max_acceleration (m/s^2), max_jerk (m/s^3)."""

    stiffness: float = bounded(200.0, low=0.0, high=1e4, unit="N/m")
    damping: float = bounded(5.0, low=0.0, high=1e3, unit="N s/m")
    tremor_amplitude: float = bounded(2e-5, low=0.0, high=1e-3, unit="m")
    reaction_delay: float = bounded(0.05, low=0.0, high=2.0, unit="s")
    max_velocity: float = bounded(0.005, low=0.0, strict=True, high=SPEED_M_S, unit="m/s")
    max_acceleration: float = bounded(0.05, low=0.0, strict=True, high=1e3, unit="m/s^2")
    max_jerk: float = bounded(1.0, low=0.0, strict=True, high=1e6, unit="m/s^3")

    def __post_init__(self) -> None:
        # Upper bounds an order of magnitude past any human hand (docs/safety.md, "Input
        # bounds"): beyond them a number is a typo, and 1e308 N/m overflows the spring to NaN.
        check_bounds(self, "operator.hand", error=SimError)


@dataclass(frozen=True)
class Segment:
    """One step of the script: `move` (to target, m, at up to speed m/s), `hold` (duration s),
    `push` (add force N for duration s while holding), `release` (let go for duration s),
    `clutch` (press the clutch for duration s while holding)."""

    kind: str
    target: np.ndarray | None = None
    speed: float | None = None
    duration: float = 0.0
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))


class ScriptedOperator:
    def __init__(
        self, script: list[Segment], start: np.ndarray, params: HandParams, seed: int, dt: float = 0.001
    ) -> None:
        if not script:
            raise SimError("operator.script: expected at least one segment")
        self.script, self.params, self.dt = list(script), params, dt
        self._otg = Ruckig(3, dt)
        self._input, self._output = InputParameter(3), OutputParameter(3)
        start = np.asarray(start, dtype=float)
        self._input.current_position = start.tolist()
        self._input.current_velocity = [0.0, 0.0, 0.0]
        self._input.current_acceleration = [0.0, 0.0, 0.0]
        self._target = tuple(start.tolist())
        self._target_velocity = (0.0, 0.0, 0.0)
        rng = np.random.default_rng(seed)
        # Tremor: 6 sinusoids per axis, 8-12 Hz, random phases; scaled to the RMS asked for.
        self._tremor_frequency = rng.uniform(8.0, 12.0, size=(6, 3))
        self._tremor_phase = rng.uniform(0.0, 2 * np.pi, size=(6, 3))
        self._tremor_gain = params.tremor_amplitude * math.sqrt(2.0 / 6.0)
        self._tremor_block: list[list[float]] = []
        self._tremor_index = 0
        delay = round(params.reaction_delay / dt)
        at_rest = (tuple(start.tolist()), (0.0, 0.0, 0.0))
        self._delayed: deque[tuple[tuple[float, ...], tuple[float, ...]]] = deque(
            [at_rest] * (delay + 1), maxlen=delay + 1
        )
        self._segment, self._segment_start, self._ticks = 0, 0, 0
        self._begin_segment()
        self.clutch = False
        self.holding = True
        self.finished = False

    def _begin_segment(self) -> None:
        self._segment_start = self._ticks
        segment = self.script[self._segment]
        if segment.kind == "move":
            speed = segment.speed or self.params.max_velocity
            self._input.target_position = segment.target.tolist()
            self._input.target_velocity = [0.0, 0.0, 0.0]
            self._input.target_acceleration = [0.0, 0.0, 0.0]
            self._input.max_velocity = [min(speed, self.params.max_velocity)] * 3
            self._input.max_acceleration = [self.params.max_acceleration] * 3
            self._input.max_jerk = [self.params.max_jerk] * 3

    def _advance_target(self) -> bool:
        """Move the intended target one tick; True when the segment is over."""
        segment = self.script[self._segment]
        if segment.kind == "move":
            result = self._otg.update(self._input, self._output)
            if result not in (Result.Working, Result.Finished):
                raise SimError(f"operator.script[{self._segment}]: ruckig failed with {result}")
            self._target = tuple(self._output.new_position)
            self._target_velocity = tuple(self._output.new_velocity)
            self._output.pass_to_input(self._input)
            return result == Result.Finished
        self._target_velocity = (0.0, 0.0, 0.0)
        return (self._ticks - self._segment_start) * self.dt >= segment.duration

    @property
    def target(self) -> np.ndarray:
        """The intended hand position now (m, world), before delay and tremor."""
        return np.array(self._target)

    @property
    def target_xyz(self) -> Vec3:
        """`target` as 3 floats."""
        return self._target

    @property
    def target_velocity(self) -> np.ndarray:
        return np.array(self._target_velocity)

    def _tremor(self) -> list[float]:
        """The tremor displacement (m, 3) at the current tick, evaluated 1024 ticks at a time."""
        if self._tremor_index == len(self._tremor_block):
            first = self._ticks
            t = (first + np.arange(1024))[:, None, None] * self.dt
            phases = 2 * np.pi * self._tremor_frequency * t + self._tremor_phase
            self._tremor_block = (self._tremor_gain * np.sin(phases).sum(axis=1)).tolist()
            self._tremor_index = 0
        value = self._tremor_block[self._tremor_index]
        self._tremor_index += 1
        return value

    @property
    def segment(self) -> Segment:
        return self.script[min(self._segment, len(self.script) - 1)]

    def step(
        self, handle_position: np.ndarray | Vec3, handle_velocity: np.ndarray | Vec3
    ) -> tuple[float, ...]:
        """The hand's wrench on the handle this tick (6 floats), world frame, N and N m, from
        the handle's position (m) and velocity (m/s), arrays or floats."""
        if not self.finished and self._advance_target():
            if self._segment + 1 < len(self.script):
                self._segment += 1
                self._begin_segment()
            else:
                self.finished = True
        self._ticks += 1
        segment = self.segment
        self.clutch = segment.kind == "clutch"
        self.holding = segment.kind != "release"
        self._delayed.append((self._target, self._target_velocity))
        (tx, ty, tz), (ux, uy, uz) = self._delayed[0]
        ex, ey, ez = self._tremor()
        if not self.holding:
            return _NO_WRENCH
        k, c = self.params.stiffness, self.params.damping
        px, py, pz = handle_position.tolist() if isinstance(handle_position, np.ndarray) else handle_position
        vx, vy, vz = handle_velocity.tolist() if isinstance(handle_velocity, np.ndarray) else handle_velocity
        fx = k * (tx + ex - px) + c * (ux - vx)
        fy = k * (ty + ey - py) + c * (uy - vy)
        fz = k * (tz + ez - pz) + c * (uz - vz)
        if segment.kind == "push":
            gx, gy, gz = segment.force.tolist()
            fx, fy, fz = fx + gx, fy + gy, fz + gz
        return (fx, fy, fz, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ScriptStep:
    """One entry of the script as written (start-independent): `kind` is its key (hold,
    move_by, move_to, follow, peel, push, release, clutch); `duration` (s), `force` (N, push),
    `speed` (m/s, a move's; None: the hand's), `vector` (m: move_by's displacement, move_to's
    target, peel's direction), `points` (m, follow's path), `distance` (m, peel's)."""

    kind: str
    duration: float = 0.0
    force: np.ndarray | None = None
    speed: float | None = None
    vector: np.ndarray | None = None
    points: tuple[np.ndarray, ...] = ()
    distance: float | None = None

    @property
    def moves(self) -> bool:
        return self.kind in MOVES


MOVES = ("move_by", "move_to", "follow", "peel")


@dataclass(frozen=True)
class Script:
    """An operator script, parsed once; `place(start)` chains its moves from a start point."""

    steps: tuple[ScriptStep, ...]

    def place(self, start: np.ndarray) -> list[Segment]:
        """The segments the operator runs, relative moves resolved from `start` (m, world)."""
        segments, position = [], np.asarray(start, dtype=float).copy()
        for step in self.steps:
            if step.kind in ("hold", "release", "clutch"):
                segments.append(Segment(step.kind, duration=step.duration))
                continue
            if step.kind == "push":
                segments.append(Segment("push", force=step.force, duration=step.duration))
                continue
            if step.kind == "follow":
                targets = list(step.points)
            elif step.kind == "peel":
                direction = step.vector
                targets = [position + direction / float(np.linalg.norm(direction)) * step.distance]
            else:
                targets = [position + step.vector if step.kind == "move_by" else step.vector]
            for target in targets:
                position = target
                segments.append(Segment("move", target=position.copy(), speed=step.speed))
        return segments


def _bounded(reader: Reader, value: object, key: str, bound: float, unit: str) -> np.ndarray:
    """A 3-vector whose components are within +-bound (unit)."""
    vector = reader.vector(value, key, unit=unit)
    if np.max(np.abs(vector)) > bound:
        raise reader.fail(key, value, f"components within +-{bound:g} {unit}")
    return vector


def _duration(reader: Reader, value: object, key: str) -> float:
    return reader.number(value, key, minimum=0.0, maximum=SEGMENT_S, unit="s")


def _timed(reader: Reader, entry: dict, key: str, kind: str) -> ScriptStep:
    return ScriptStep(kind, duration=_duration(reader, entry[kind], f"{key}.{kind}"))


def _push(reader: Reader, entry: dict, key: str, kind: str) -> ScriptStep:
    duration = _duration(reader, entry.get("duration", 1.0), f"{key}.duration")
    return ScriptStep(
        "push", duration=duration, force=_bounded(reader, entry["push"], f"{key}.push", PUSH_N, "N")
    )


def _move(reader: Reader, entry: dict, key: str, kind: str) -> ScriptStep:
    speed = entry.get("speed")
    if speed is not None:
        speed = reader.number(speed, f"{key}.speed", positive=True, maximum=SPEED_M_S, unit="m/s")
    value = entry[kind]
    if kind == "follow":
        points = reader.sequence(value, f"{key}.follow", "[x, y, z] points", empty=False)
        targets = tuple(_bounded(reader, p, f"{key}.follow[{j}]", REACH_M, "m") for j, p in enumerate(points))
        return ScriptStep(kind, speed=speed, points=targets)
    if kind != "peel":
        return ScriptStep(kind, speed=speed, vector=_bounded(reader, value, f"{key}.{kind}", REACH_M, "m"))
    direction = reader.direction(value, f"{key}.peel")
    if "distance" not in entry:
        raise reader.fail(f"{key}.distance", None, "a distance (m): how far to peel")
    distance = reader.number(entry["distance"], f"{key}.distance", minimum=0.0, maximum=REACH_M, unit="m")
    return ScriptStep(kind, speed=speed, vector=direction, distance=distance)


def _within(bound: float, unit: str, note: str = "") -> js.Schema:
    """`_bounded`: 3 numbers within +-bound."""
    return {
        **js.vector(3, unit=unit, note=note),
        "items": {"type": "number", "minimum": -bound, "maximum": bound},
    }


_DURATION = js.number(minimum=0.0, maximum=SEGMENT_S, unit="s")
_SPEED = {
    **js.number(positive=True, maximum=SPEED_M_S, unit="m/s", note="Null: the hand's max_velocity."),
    "type": ["number", "null"],
}
SEGMENTS = Kinds("segment")
for _name in ("hold", "release", "clutch"):
    SEGMENTS.add(_name, _timed, fields={_name: _DURATION})
SEGMENTS.add("move_by", _move, fields={"move_by": _within(REACH_M, "m", "A displacement."), "speed": _SPEED})
SEGMENTS.add(
    "move_to", _move, fields={"move_to": _within(REACH_M, "m", "A target (world)."), "speed": _SPEED}
)
SEGMENTS.add(
    "follow",
    _move,
    fields={"follow": {"type": "array", "items": _within(REACH_M, "m"), "minItems": 1}, "speed": _SPEED},
)
SEGMENTS.add(
    "peel",
    _move,
    fields={
        "peel": js.direction("Pull along it."),
        "distance": js.number(minimum=0.0, maximum=REACH_M, unit="m", note="How far to peel."),
        "speed": _SPEED,
    },
    also={"required": ["peel", "distance"]},  # `_move` requires it
)
SEGMENTS.add(
    "push",
    _push,
    fields={
        "push": _within(PUSH_N, "N", "A force added while holding."),
        "duration": {**_DURATION, "default": 1.0},
    },
)


def script_schema() -> js.Schema:
    """The JSON Schema of `operator.script`: a non-empty list of segments, each told by its key."""
    return {"type": "array", "items": SEGMENTS.schema(keyed=True), "minItems": 1}


def read_script(reader: Reader, data: object, key: str = "operator.script") -> Script:
    """Segments from YAML: {hold: s} | {move_by: [dx, dy, dz], speed: m/s} |
    {move_to: [x, y, z], speed} | {follow: [[x, y, z], ...], speed} (a path, chained state to
    state) | {peel: [dx, dy, dz], distance: m, speed} (pull along a direction) |
    {push: [fx, fy, fz], duration: s} | {release: s} | {clutch: s}."""
    entries = reader.sequence(data, key, "segments", empty=False)
    return Script(tuple(SEGMENTS.read_keyed(reader, entry, f"{key}[{i}]") for i, entry in enumerate(entries)))


def parse_script(data: object, file: str, start: np.ndarray, key: str = "operator.script") -> list[Segment]:
    """`read_script` of `file`, placed at `start` (m, world)."""
    return read_script(Reader(file), data, key).place(start)
