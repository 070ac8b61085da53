"""The operator's script (`operator.script`): its segments as written, read through a `Kinds`
registry (errors name the key), and placed at the hand's start into the segments it runs.

Written segments (docs/operator.md, "Script"):
  {hold: s} | {release: s} | {clutch: s} | {push: [fx, fy, fz], duration: s}
  {push: [dx, dy, dz], force: N, duration: s}   (a direction and the push's size)
  {move_by: [dx, dy, dz], speed} | {move_to: [x, y, z], speed} | {follow: [[x, y, z], ...], speed}
      planned moves (ruckig, per-axis speed), the seen error corrected on top;
  {trace_path: [[x, y, z], ...] | wire, offset: m, length: m, speed} | {approach: [x, y, z], speed}
      a path followed at a path speed, slowed by the speed-accuracy rule; `wire`: the phantom's
      wire as the operator sees it (the registered model when the session registers), `offset`
      m outward from the phantom's centre, from its point nearest the hand forward, `length` m
      of it (null: to its end);
  {peel: [dx, dy, dz], distance: m, speed}
      a pull along a direction at a path speed until the *seen* tip has moved `distance` along it;
  {force_steps: [dx, dy, dz], start: N, step: N, stop: N, dwell: s, travel: m}
      the force-controlled protocol (sims/force_protocol.py): a `force` segment per level.
Speeds are m/s; null: the hand's max_velocity (times its speed_factor, at most max_velocity).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core import schema as js
from core.config import Kinds, Reader
from sims.errors import SimError
from sims.force_protocol import FIELDS as FORCE_FIELDS
from sims.force_protocol import read_force_steps
from sims.hand import PUSH_N, REACH_M, SEGMENT_S, SPEED_M_S

MOVES = ("move_by", "move_to", "follow", "peel", "trace_path", "approach")
PATHS = ("peel", "trace_path", "approach")  # speed along the path, not per axis


@dataclass(frozen=True)
class Segment:
    """One placed step the operator runs: `move` (to `target`, m, ruckig at up to `speed` m/s per
    axis), `path` (along the polyline `points`, m, at up to `speed` m/s along it; a peel's
    `direction` and seen `distance`, m, end it), `hold`, `push` (`force` N added), `release`,
    `clutch`, each for `duration` s; `force` (one level of a force protocol: the tip force
    `force` N along the unit `direction`, for `duration` s, or until the seen tip moved `distance`
    m from where the protocol began). `force_xyz` is `force` as 3 floats, made once: the hand
    reads it every tick of a push or a level."""

    kind: str
    target: np.ndarray | None = None
    speed: float | None = None
    duration: float = 0.0
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    points: np.ndarray | None = None
    direction: np.ndarray | None = None
    distance: float | None = None
    force_xyz: tuple[float, float, float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "force_xyz", tuple(float(x) for x in np.asarray(self.force).ravel()[:3]))


@dataclass(frozen=True)
class ScriptStep:
    """One entry of the script as written (start-independent): `kind` is its key; `duration`
    (s), `force` (N, push), `speed` (m/s; None: the hand's), `vector` (m: move_by's displacement,
    move_to's and approach's target, peel's direction), `points` (m, follow's and trace_path's
    path), `distance` (m, peel's), `wire` (trace_path: the phantom's wire), `offset` (m, off it),
    `length` (m, how much of the wire; None: to its end); a force protocol's `levels` (N), its
    direction in `vector`, its dwell in `duration` and its `travel` (m)."""

    kind: str
    duration: float = 0.0
    force: np.ndarray | None = None
    speed: float | None = None
    vector: np.ndarray | None = None
    points: tuple[np.ndarray, ...] = ()
    distance: float | None = None
    wire: bool = False
    offset: float = 0.0
    length: float | None = None
    levels: tuple[float, ...] = ()
    travel: float = 0.0

    @property
    def segment_count(self) -> int:
        """The segments `Script.place` makes of it: a follow's points, a protocol's levels, else 1."""
        if self.kind == "follow":
            return len(self.points)
        return len(self.levels) if self.kind == "force_steps" else 1

    @property
    def moves(self) -> bool:
        return self.kind in MOVES


def seen_wire(geometry: dict[str, np.ndarray], offset: float) -> np.ndarray:
    """The phantom's wire (m, world) `offset` m outward from the centre of its vertices, as the
    phantom_wire constraint places its curve."""
    wire = geometry["wire"]
    outward = wire - geometry["vertices"].mean(axis=0)
    return wire + offset * outward / np.linalg.norm(outward, axis=1, keepdims=True)


def wire_ahead(wire: np.ndarray, position: np.ndarray, length: float | None) -> np.ndarray:
    """The part of the polyline `wire` (m) from its point nearest `position`, forward (toward its
    last point), `length` m along it (None: to its end)."""
    starts, pieces = wire[:-1], np.diff(wire, axis=0)
    squared = np.maximum(np.einsum("ij,ij->i", pieces, pieces), 1e-300)
    t = np.clip(np.einsum("ij,ij->i", position - starts, pieces) / squared, 0.0, 1.0)
    nearest = starts + t[:, None] * pieces
    j = int(np.argmin(np.linalg.norm(nearest - position, axis=1)))
    path = np.vstack([nearest[j], wire[j + 1 :]])
    if length is None:
        return path
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]
    end = int(np.searchsorted(arc, length))
    if end >= len(path):
        return path  # the wire is shorter: its end
    share = (length - arc[end - 1]) / (arc[end] - arc[end - 1])
    return np.vstack([path[:end], path[end - 1] + share * (path[end] - path[end - 1])])


@dataclass(frozen=True)
class Script:
    """An operator script, parsed once; `place(start)` chains its moves from a start point."""

    steps: tuple[ScriptStep, ...]

    @property
    def wire_steps(self) -> tuple[int, ...]:
        """The indices of the steps that trace the phantom's wire."""
        return tuple(i for i, step in enumerate(self.steps) if step.wire)

    @property
    def segment_kinds(self) -> tuple[str, ...]:
        """The written kind of each segment `place` makes, in order (a `follow` makes one segment
        of kind `follow` per point, a `force_steps` one of its kind per level, every other step one
        segment of its own kind): what `operator/segment` indexes."""
        return tuple(step.kind for step in self.steps for _ in range(step.segment_count))

    def place(self, start: np.ndarray, geometry: dict[str, np.ndarray] | None = None) -> list[Segment]:
        """The segments the operator runs, relative moves resolved from `start` (m, world or the
        master's frame); `geometry`: the phantom as the operator sees it (trace_path: wire)."""
        segments, position = [], np.asarray(start, dtype=float).copy()
        for index, step in enumerate(self.steps):
            if step.kind in ("hold", "release", "clutch", "push"):
                force = step.force if step.force is not None else np.zeros(3)
                segments.append(Segment(step.kind, duration=step.duration, force=force))
            elif step.kind == "force_steps":
                segments.extend(
                    Segment(
                        "force",
                        duration=step.duration,
                        force=level * step.vector,
                        direction=step.vector,
                        distance=step.travel,
                    )
                    for level in step.levels
                )
            elif step.kind in PATHS:
                points = self._path(index, step, position, geometry)
                segments.append(
                    Segment(
                        "path",
                        speed=step.speed,
                        points=points,
                        direction=step.vector if step.kind == "peel" else None,
                        distance=step.distance,
                    )
                )
                position = points[-1].copy()
            else:
                targets = list(step.points) if step.kind == "follow" else [step.vector]
                if step.kind == "move_by":
                    targets = [position + step.vector]
                for target in targets:
                    position = np.asarray(target, dtype=float).copy()
                    segments.append(Segment("move", target=position.copy(), speed=step.speed))
        return segments

    def _path(self, index: int, step: ScriptStep, position: np.ndarray, geometry) -> np.ndarray:
        """The polyline (m) a path step follows from `position`."""
        if step.kind == "peel":
            unit = step.vector / float(np.linalg.norm(step.vector))
            ahead = [position + unit * step.distance]
        elif step.kind == "approach":
            ahead = [step.vector]
        elif step.wire:
            if geometry is None or "wire" not in geometry:
                raise SimError(f"operator.script[{index}].trace_path: wire needs a phantom with a wire")
            ahead = list(wire_ahead(seen_wire(geometry, step.offset), position, step.length))
        else:
            ahead = list(step.points)
        points = np.vstack([position, *ahead])
        keep = np.r_[True, np.linalg.norm(np.diff(points, axis=0), axis=1) > 0.0]
        return points[keep]  # repeated points make no zero-length piece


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
    """`push: [fx, fy, fz]` (N), or with `force` (N) a direction scaled to that force (so that
    a study can vary the direction and the force as two factors)."""
    duration = _duration(reader, entry.get("duration", 1.0), f"{key}.duration")
    if entry.get("force") is None:
        force = _bounded(reader, entry["push"], f"{key}.push", PUSH_N, "N")
    else:
        direction = reader.direction(entry["push"], f"{key}.push")
        size = reader.number(entry["force"], f"{key}.force", minimum=0.0, maximum=PUSH_N, unit="N")
        force = direction * (size / float(np.linalg.norm(direction)))
    return ScriptStep("push", duration=duration, force=force)


def _speed(reader: Reader, entry: dict, key: str) -> float | None:
    speed = entry.get("speed")
    if speed is None:
        return None
    return reader.number(speed, f"{key}.speed", positive=True, maximum=SPEED_M_S, unit="m/s")


def _points(reader: Reader, value: object, key: str) -> tuple[np.ndarray, ...]:
    points = reader.sequence(value, key, "[x, y, z] points", empty=False)
    return tuple(_bounded(reader, p, f"{key}[{j}]", REACH_M, "m") for j, p in enumerate(points))


def _move(reader: Reader, entry: dict, key: str, kind: str) -> ScriptStep:
    speed, value = _speed(reader, entry, key), entry[kind]
    if kind == "follow":
        return ScriptStep(kind, speed=speed, points=_points(reader, value, f"{key}.follow"))
    return ScriptStep(kind, speed=speed, vector=_bounded(reader, value, f"{key}.{kind}", REACH_M, "m"))


def _peel(reader: Reader, entry: dict, key: str, kind: str) -> ScriptStep:
    direction = reader.direction(entry["peel"], f"{key}.peel")
    if "distance" not in entry:
        raise reader.fail(f"{key}.distance", None, "a distance (m): how far to peel")
    distance = reader.number(entry["distance"], f"{key}.distance", positive=True, maximum=REACH_M, unit="m")
    return ScriptStep(kind, speed=_speed(reader, entry, key), vector=direction, distance=distance)


def _force_steps(reader: Reader, entry: dict, key: str, kind: str) -> ScriptStep:
    direction, levels, dwell, travel = read_force_steps(reader, entry, key)
    return ScriptStep(kind, duration=dwell, vector=direction, levels=levels, travel=travel)


def _trace_path(reader: Reader, entry: dict, key: str, kind: str) -> ScriptStep:
    value, speed = entry["trace_path"], _speed(reader, entry, key)
    offset = reader.number(entry.get("offset", 0.0), f"{key}.offset", minimum=-0.1, maximum=0.1, unit="m")
    length = entry.get("length")
    if length is not None:
        length = reader.number(length, f"{key}.length", positive=True, maximum=REACH_M, unit="m")
    if value == "wire":
        return ScriptStep(kind, speed=speed, wire=True, offset=offset, length=length)
    if isinstance(value, str) or "offset" in entry or "length" in entry:
        what = "a list of [x, y, z] points (m), or wire (with its offset and length)"
        raise reader.fail(f"{key}.trace_path", value, what)
    return ScriptStep(kind, speed=speed, points=_points(reader, value, f"{key}.trace_path"))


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
_PATH = {"type": "array", "items": _within(REACH_M, "m"), "minItems": 1}
SEGMENTS = Kinds("segment")
for _name in ("hold", "release", "clutch"):
    SEGMENTS.add(_name, _timed, fields={_name: _DURATION})
SEGMENTS.add("move_by", _move, fields={"move_by": _within(REACH_M, "m", "A displacement."), "speed": _SPEED})
SEGMENTS.add(
    "move_to", _move, fields={"move_to": _within(REACH_M, "m", "A target (world)."), "speed": _SPEED}
)
SEGMENTS.add("follow", _move, fields={"follow": _PATH, "speed": _SPEED})
SEGMENTS.add(
    "approach",
    _move,
    fields={"approach": _within(REACH_M, "m", "A point to reach, closed loop."), "speed": _SPEED},
)
SEGMENTS.add(
    "trace_path",
    _trace_path,
    fields={
        "trace_path": {
            "oneOf": [_PATH, {"const": "wire", "description": "The phantom's wire, as the operator sees it."}]
        },
        "offset": {
            **js.number(minimum=-0.1, maximum=0.1, unit="m", note="Outward off the wire."),
            "default": 0.0,
        },
        "length": {
            **js.number(
                positive=True, maximum=REACH_M, unit="m", note="How much of the wire; null: to its end."
            ),
            "type": ["number", "null"],
        },
        "speed": _SPEED,
    },
)
SEGMENTS.add(
    "peel",
    _peel,
    fields={
        "peel": js.direction("Pull along it."),
        "distance": js.number(positive=True, maximum=REACH_M, unit="m", note="How far the seen tip moves."),
        "speed": _SPEED,
    },
    also={"required": ["peel", "distance"]},  # `_peel` requires it
)
SEGMENTS.add("force_steps", _force_steps, fields=FORCE_FIELDS, also={"required": ["start", "step", "stop"]})
SEGMENTS.add(
    "push",
    _push,
    fields={
        "push": _within(PUSH_N, "N", "A force added while holding (with `force`: its direction)."),
        "force": {
            **js.number(minimum=0.0, maximum=PUSH_N, unit="N", note="The push's size; null: `push` is it."),
            "type": ["number", "null"],
        },
        "duration": {**_DURATION, "default": 1.0},
    },
)


def script_schema() -> js.Schema:
    """The JSON Schema of `operator.script`: a non-empty list of segments, each told by its key."""
    return {"type": "array", "items": SEGMENTS.schema(keyed=True), "minItems": 1}


def read_script(reader: Reader, data: object, key: str = "operator.script") -> Script:
    """The script from YAML (the module docstring lists the segments)."""
    entries = reader.sequence(data, key, "segments", empty=False)
    steps = tuple(SEGMENTS.read_keyed(reader, entry, f"{key}[{i}]") for i, entry in enumerate(entries))
    _check_protocol_order(reader, steps, key)
    return Script(steps)


# placed from where the hand is at load: after a protocol (the tool moved by its travel) they
# would start from before it
_RELATIVE = ("move_by", *PATHS)


def _check_protocol_order(reader: Reader, steps: tuple[ScriptStep, ...], key: str) -> None:
    """A force protocol (sims/force_protocol.py) is the script's only one, not its last step (a
    finished plan holds no force: the step after it says what the hand does next), and no step
    after it is placed relative to the hand's start (move_by, peel, trace_path, approach: the
    protocol moves the tool by up to its travel, so they would start from before it)."""
    protocols = [i for i, step in enumerate(steps) if step.kind == "force_steps"]
    if not protocols:
        return
    first = protocols[0]
    if len(protocols) > 1:
        raise reader.fail(
            f"{key}[{protocols[1]}].force_steps",
            "a second protocol",
            f"one force_steps protocol a script (the first is {key}[{first}]): a study varies it instead",
        )
    if first == len(steps) - 1:
        raise reader.fail(
            f"{key}[{first}].force_steps",
            "the script's last step",
            "a step after the protocol (e.g. {release: 1.0}): a finished plan holds no force",
        )
    for i in range(first + 1, len(steps)):
        if steps[i].kind in _RELATIVE:
            raise reader.fail(
                f"{key}[{i}].{steps[i].kind}",
                steps[i].kind,
                f"an absolute step (move_to, follow, hold, release, clutch, push) after the force"
                f" protocol at {key}[{first}]: a relative one is placed from before the protocol,"
                f" which moved the tool",
            )


def parse_script(
    data: object,
    file: str,
    start: np.ndarray,
    key: str = "operator.script",
    geometry: dict[str, np.ndarray] | None = None,
) -> list[Segment]:
    """`read_script` of `file`, placed at `start` (m, world)."""
    return read_script(Reader(file), data, key).place(start, geometry)
