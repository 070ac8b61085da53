"""The scene's time-varying entities: what each is made of (declared by the session as it is
set up, sent to the writer in its LAYOUT message) and how the writer process turns the rows of
a chunk into its archetype's columns (`send_columns`, one call an entity a chunk).

An entity reads its `sources` (trace channels) at the scene's ticks, every `every` ticks (10:
100 Hz at the 1 kHz tick): a channel written every tick is sampled (its rows 0, every, ...), a
channel of the scene's own (`TraceRecorder.channel(..., every=)`) is read whole. Most entities
come from channels the loop writes anyway (the tip's pose, the tissue force, the peel), so they
cost the loop nothing; the loop writes a row every `every` ticks of the few that are not (the
joint positions, the master's mapping).

Kinds (docs/traces.md, "Scene"):
- `pose`: Transform3D from a position (3) and a rotation, xyzw quaternion (4) or row-major
  matrix (9);
- `placement`: Transform3D from a translation and a uniform scale (4: x, y, z, scale);
- `trail`: LineStrips3D of the last `length` positions (the tip's recent trajectory);
- `arrow`: Arrows3D at a position, the vector times `scale` (m per N), labelled with its norm
  in mN;
- `flap`: LineStrips3D of 2 points, from the membrane's front to the tip;
- `peeled`: LineStrips3D of `count` points along the front's path, from its start to the front;
- `joints`: the robot (`teleop.scene.robot`): its URDF `urdf` logged once, and a Transform3D a
  joint of `joints` from the joint positions.
"""

from __future__ import annotations

import json
from collections import deque
from dataclasses import dataclass, field

import numpy as np

SCENE_EVERY = 10  # ticks between the scene's rows: 100 Hz at the 1 kHz tick
TRAIL_LENGTH = 50  # scene rows in the tip's trail: 0.5 s at 100 Hz
PEELED_POINTS = 16  # points of the peeled track (a fixed count: a circle's arc needs several)
STEER_FRONT = slice(5, 8)  # a steering front's position in its `tissue/peel` (sims/membrane_steer.py)
STEER_TRACK_STEP = 5e-5  # m of a steering front's travel between its track's points
FORCE_SCALE = 1.0  # m per N of the force arrow: 1 mm per mN
KINDS = ("pose", "placement", "trail", "arrow", "flap", "peeled", "joints")
TORN = (220, 40, 40)
FLAP = (255, 140, 60)


@dataclass(frozen=True)
class Moving:
    """An entity of the scene over time: its path, kind, source channels, its rate (a row
    every `every` ticks) and the kind's parameters (JSON values)."""

    entity: str
    kind: str
    sources: tuple[str, ...]
    every: int = SCENE_EVERY
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"scene entity {self.entity!r}: kind {self.kind!r}: expected one of {KINDS}")

    def to_json(self) -> list:
        return [self.entity, self.kind, list(self.sources), self.every, self.params]

    @staticmethod
    def from_json(value: list) -> Moving:
        entity, kind, sources, every, params = value
        return Moving(str(entity), str(kind), tuple(sources), int(every), dict(params))


def front_params(path) -> dict:
    """A membrane's front path (`sims.membrane.FrontPath`) as JSON parameters."""
    if getattr(path, "steers", False):  # sims.membrane_steer.SteerPath: the front is recorded
        return {"start": path.start.tolist(), "direction": path.direction.tolist(), "steer": True}
    if path.center is None:
        return {"start": path.start.tolist(), "direction": path.direction.tolist()}
    return {"start": path.start.tolist(), "center": path.center.tolist()}


class Columns:
    """The writer's side: each entity's columns for one chunk's scene rows. It keeps what spans
    chunks: each trail's last positions."""

    def __init__(self, entities: list[Moving], recording) -> None:
        import rerun as rr

        from teleop.scene.robot import Robot

        self.rr = rr
        self.entities = entities
        self.robots = {
            m.entity: Robot(recording, m.params["urdf"], list(m.params["joints"]))
            for m in entities
            if m.kind == "joints"
        }
        self.trails = {m.entity: deque(maxlen=int(m.params.get("length", TRAIL_LENGTH))) for m in entities}
        self.paths = {m.entity: _front_path(m.params) for m in entities if m.kind in ("flap", "peeled")}
        self.tracks: dict[str, list[np.ndarray]] = {}  # steering fronts' peeled tracks

    def of(self, moving: Moving, samples: list[np.ndarray]) -> tuple[str, object, int]:
        """(entity, archetype columns, rows a tick) of `moving` at its ticks this chunk
        (`samples`: each source's values at those ticks, (n, width)); a robot has a row a
        joint a tick, every other kind one."""
        if moving.kind == "joints":
            robot = self.robots[moving.entity]
            return robot.entity + "/joints", robot.columns(*samples), len(robot.joints)
        return moving.entity, getattr(self, f"_{moving.kind}")(moving, *samples), 1

    def _pose(self, moving: Moving, position: np.ndarray, rotation: np.ndarray):
        if rotation.shape[1] == 9:
            return self.rr.Transform3D.columns(translation=position, mat3x3=rotation.reshape(-1, 3, 3))
        return self.rr.Transform3D.columns(translation=position, quaternion=rotation)

    def _placement(self, moving: Moving, placement: np.ndarray):
        scale = np.repeat(placement[:, 3:4], 3, axis=1)
        return self.rr.Transform3D.columns(translation=placement[:, :3], scale=scale)

    def _trail(self, moving: Moving, position: np.ndarray):
        """Row i: the last `length` finite positions up to it, this chunk's and the ones before."""
        history = self.trails[moving.entity]
        length = history.maxlen
        finite = np.isfinite(position).all(axis=1)
        points = np.vstack((np.array(history).reshape(-1, 3), position[finite]))
        ends = len(history) + np.cumsum(finite)  # row i's strip ends before points[ends[i]]
        lines = [points[max(0, end - length) : end] for end in ends.tolist()]
        history.extend(position[finite])
        return self.rr.LineStrips3D.columns(strips=lines)

    def _arrow(self, moving: Moving, origin: np.ndarray, vector: np.ndarray):
        scale = float(moving.params.get("scale", FORCE_SCALE))
        norms = np.linalg.norm(vector, axis=1)
        labels = [f"{1e3 * n:.2f} mN" for n in norms.tolist()]
        return self.rr.Arrows3D.columns(origins=origin, vectors=vector * scale, labels=labels)

    def _flap(self, moving: Moving, tip: np.ndarray, peel: np.ndarray):
        if moving.params.get("steer"):  # a steering front's position: `tissue/peel` columns 5-7
            fronts = peel[:, STEER_FRONT]
        else:
            fronts = self.paths[moving.entity](np.nan_to_num(peel[:, 0]))
        colors = np.where(peel[:, 3:4] > 0, TORN, FLAP).astype(np.uint8)
        return self.rr.LineStrips3D.columns(strips=np.stack((fronts, tip), axis=1), colors=colors)

    def _peeled(self, moving: Moving, peel: np.ndarray):
        if moving.params.get("steer"):
            return self._steered(moving, peel[:, STEER_FRONT])
        path, count = self.paths[moving.entity], int(moving.params.get("count", PEELED_POINTS))
        along = np.outer(np.nan_to_num(peel[:, 0]), np.linspace(0.0, 1.0, count))
        return self.rr.LineStrips3D.columns(strips=path(along.reshape(-1)).reshape(-1, count, 3))

    def _steered(self, moving: Moving, fronts: np.ndarray):
        """A steering front's peeled track: its recorded positions, one kept every
        STEER_TRACK_STEP of travel (the track spans chunks: `self.tracks`)."""
        track = self.tracks.setdefault(moving.entity, [])
        strips = []
        for front in fronts:
            if np.isfinite(front).all() and (
                not track or np.linalg.norm(front - track[-1]) >= STEER_TRACK_STEP
            ):
                track.append(front.copy())
            strips.append(np.array(track + [front]) if np.isfinite(front).all() else np.array(track))
        return self.rr.LineStrips3D.columns(strips=strips)


def _front_path(params: dict):
    """The front's position after peeling u (m), for arrays of u: `sims.membrane.FrontPath.at`
    in numpy (a line from the start, or counter-clockwise about the centre seen from +z)."""
    start = np.asarray(params["start"], dtype=float)
    if "direction" in params:
        direction = np.asarray(params["direction"], dtype=float)
        direction = direction / np.linalg.norm(direction)
        return lambda u: start + np.multiply.outer(u, direction)
    center = np.asarray(params["center"], dtype=float)
    radius = float(np.linalg.norm(start - center))
    angle0 = np.arctan2(start[1] - center[1], start[0] - center[0])

    def at(u: np.ndarray) -> np.ndarray:
        angle = angle0 + np.asarray(u) / radius
        z = np.full(np.shape(angle), start[2])
        return np.stack((center[0] + radius * np.cos(angle), center[1] + radius * np.sin(angle), z), axis=-1)

    return at


def encode(entities: list[Moving]) -> str:
    return json.dumps([m.to_json() for m in entities])
