"""The `sim:` section of a session file, validated, and the slave side built from it.

```yaml
sim:
  seed: 0                      # sensor noise streams; the physics is deterministic anyway
  world: {timestep: 0.001, solver_iterations: 100, contact_slop: 1.0e-6, friction: 0.3, gui: false}
  robot:
    kind: steady_hand          # steady_hand | arm
    q: [0, 0, 0, 0, 0]         # start (m / rad); default: the robot's home
    tool: {shaft_length: 0.03, shaft_diameter: 0.0009}
    max_tip_speed: 0.05        # m/s; default by kind (docs/safety.md); at most what the joints reach
    max_tip_angular_speed: 1.0 # rad/s
  tip_sensor: {noise: 0.00025, bias_drift: 0.0, quantization: 0.0, dropout_probability: 0.0,
               spike_probability: 0.0, spike_magnitude: 0.005, range: 0.025}
  handle_sensor: {noise: 0.01, range: 12.0}
  tissue:                      # absent or null: free space
    kind: slab                 # slab | sphere | membrane
    point: [0, 0, 0.139]       # slab: a point on the surface; normal: outward
    normal: [0, 0, 1]
    stiffness: 316.227766      # Hunt-Crossley k (N/m^n), exponent n, damping alpha (s/m)
  phantom: {kind: sinus, seed: 0, position: [0, 0, 0], collide: true}   # sinus | skull; optional
```
A membrane: `{kind: membrane, front: [x, y, z], path: {line: [dx, dy, dz]} | {circle: [cx, cy, cz]},
grasp: [x, y, z] (default: the tip at start), toe_tension, toe_stretch, toe_curvature,
adhesion_hard, adhesion_soft, soft_direction, tensile_strength, peel_viscosity, width}`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sims.contact import HuntCrossleyParams, SlabContact, SphereContact
from sims.errors import SimConfigError, SimError
from sims.membrane import FrontPath, MembraneParams, PeelableMembrane
from sims.phantoms import load_into, sinus_cavity, skull_phantom
from sims.robots import (
    ARM_HOME,
    STEADY_HAND_HOME,
    TIP_SPEEDS,
    SlaveRobot,
    make_arm,
    make_steady_hand,
    reachable_tip_speed,
)
from sims.sensor import HANDLE_RANGE, SensorModel, SensorParams
from sims.slave import SlaveSide
from sims.urdf import ToolParams, iiwa_tool_urdf, steady_hand_urdf
from sims.world import World, WorldParams

ROBOTS = {"arm": make_arm, "steady_hand": make_steady_hand}
_URDFS = {"arm": iiwa_tool_urdf, "steady_hand": steady_hand_urdf}
_HOMES = {"arm": ARM_HOME, "steady_hand": STEADY_HAND_HOME}


def _number(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)


def read_params(cls: type, data: object, file: str, key: str) -> Any:
    """A frozen parameter dataclass from a mapping: keys checked, values typed by the defaults."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise SimConfigError(file, key, data, "a mapping")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    values: dict[str, Any] = {}
    for name, value in data.items():
        if name not in fields:
            raise SimConfigError(file, f"{key}.{name}", name, f"one of the keys: {', '.join(fields)}")
        default = fields[name].default
        where = f"{key}.{name}"
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise SimConfigError(file, where, value, "true or false")
        elif isinstance(default, int) and not isinstance(default, bool):
            if isinstance(value, bool) or not isinstance(value, int):
                raise SimConfigError(file, where, value, "an integer")
        elif isinstance(default, tuple):
            if not isinstance(value, list) or len(value) != len(default) or not all(map(_number, value)):
                raise SimConfigError(file, where, value, f"a list of {len(default)} numbers")
            value = tuple(float(v) for v in value)
        elif not _number(value):
            raise SimConfigError(file, where, value, "a finite number")
        values[name] = value
    try:
        return cls(**values)
    except SimError as exc:
        head, _, rest = str(exc).partition(": ")
        field = head.rsplit(".", 1)[-1]
        expected = rest.removeprefix("expected ").rsplit(", got ", 1)[0]
        raise SimConfigError(file, f"{key}.{field}", values.get(field), expected) from exc


def _vector(data: dict, name: str, file: str, key: str, default: object = None) -> np.ndarray:
    value = data.get(name, default)
    if not isinstance(value, list) or len(value) != 3 or not all(map(_number, value)):
        raise SimConfigError(file, f"{key}.{name}", value, "a list of 3 numbers (m)")
    return np.array(value, dtype=float)


def _keys(
    data: object, file: str, key: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
) -> dict:
    if not isinstance(data, dict):
        raise SimConfigError(file, key, data, "a mapping")
    for name in data:
        if name not in allowed:
            raise SimConfigError(file, f"{key}.{name}", name, f"one of the keys: {', '.join(allowed)}")
    for name in required:
        if name not in data:
            raise SimConfigError(file, f"{key}.{name}", None, "a value (this key is required)")
    return data


@dataclass(frozen=True)
class SimConfig:
    seed: int
    world: WorldParams
    robot_kind: str
    q: np.ndarray | None
    tool: ToolParams
    tip_sensor: SensorParams
    handle_sensor: SensorParams
    tissue: dict[str, Any] | None
    phantom: dict[str, Any] | None
    file: str = "<config>"
    max_tip_speed: float = TIP_SPEEDS["steady_hand"].max_speed  # m/s
    max_tip_angular_speed: float = TIP_SPEEDS["steady_hand"].max_angular_speed  # rad/s

    def build(self) -> SlaveSide:
        """World, robot, sensors, tissue and phantom, ready to step."""
        world = World(self.world)
        robot = ROBOTS[self.robot_kind](world, self.tool, self.q)
        tip_seed, handle_seed = np.random.SeedSequence(self.seed).spawn(2)
        tip_sensor = SensorModel(self.tip_sensor, int(tip_seed.generate_state(1)[0]), world.timestep)
        handle_sensor = SensorModel(self.handle_sensor, int(handle_seed.generate_state(1)[0]), world.timestep)
        if self.phantom is not None and self.phantom["collide"]:
            load_into(world, self.phantom_mesh(), tuple(self.phantom["position"]))
        return SlaveSide(world, robot, self._tissue(robot), tip_sensor, handle_sensor)

    def phantom_geometry(self) -> dict[str, np.ndarray] | None:
        """The phantom in world coordinates: vertices, triangles and (skull) wire, fiducials."""
        if self.phantom is None:
            return None
        offset = np.asarray(self.phantom["position"], dtype=float)
        if self.phantom["kind"] == "sinus":
            mesh = sinus_cavity(self.phantom["seed"])
            return {"vertices": mesh.vertices + offset, "triangles": mesh.triangles}
        skull = skull_phantom(self.phantom["seed"])
        return {
            "vertices": skull.mesh.vertices + offset,
            "triangles": skull.mesh.triangles,
            "wire": skull.wire + offset,
            "fiducials": skull.fiducials + offset,
        }

    def phantom_mesh(self):
        if self.phantom is None:
            return None
        if self.phantom["kind"] == "sinus":
            return sinus_cavity(self.phantom["seed"])
        return skull_phantom(self.phantom["seed"]).mesh

    def _tissue(self, robot: SlaveRobot):
        spec = self.tissue
        if spec is None:
            return None
        if spec["kind"] == "slab":
            return SlabContact(spec["point"], spec["normal"], spec["params"])
        if spec["kind"] == "sphere":
            return SphereContact(spec["center"], spec["radius"], spec["params"])
        grasp = spec["grasp"] if spec["grasp"] is not None else robot.tip_point()
        return PeelableMembrane(spec["params"], spec["path"], grasp)


def _tissue(data: object, file: str, key: str) -> dict[str, Any] | None:
    if data is None:
        return None
    if not isinstance(data, dict) or data.get("kind") not in ("slab", "sphere", "membrane"):
        raise SimConfigError(
            file,
            f"{key}.kind",
            data.get("kind") if isinstance(data, dict) else data,
            "one of slab, sphere, membrane",
        )
    kind = data["kind"]
    contact = ("stiffness", "exponent", "damping")
    if kind == "slab":
        _keys(data, file, key, ("kind", "point", "normal", *contact), ("point", "normal"))
        normal = _vector(data, "normal", file, key)
        if np.linalg.norm(normal) < 1e-12:
            raise SimConfigError(file, f"{key}.normal", data["normal"], "a non-zero direction")
        params = read_params(HuntCrossleyParams, {k: data[k] for k in contact if k in data}, file, key)
        return {"kind": kind, "point": _vector(data, "point", file, key), "normal": normal, "params": params}
    if kind == "sphere":
        _keys(data, file, key, ("kind", "center", "radius", *contact), ("center", "radius"))
        radius = data["radius"]
        if not _number(radius) or radius <= 0:
            raise SimConfigError(file, f"{key}.radius", radius, "a radius > 0 (m)")
        params = read_params(HuntCrossleyParams, {k: data[k] for k in contact if k in data}, file, key)
        return {
            "kind": kind,
            "center": _vector(data, "center", file, key),
            "radius": float(radius),
            "params": params,
        }
    membrane = tuple(f.name for f in dataclasses.fields(MembraneParams))
    _keys(data, file, key, ("kind", "front", "path", "grasp", *membrane), ("front", "path"))
    front = _vector(data, "front", file, key)
    path = _keys(data["path"], file, f"{key}.path", ("line", "circle"))
    if len(path) != 1:
        raise SimConfigError(file, f"{key}.path", data["path"], "exactly one of line, circle")
    ((shape, value),) = path.items()
    target = _vector(path, shape, file, f"{key}.path")
    try:
        front_path = (
            FrontPath(front, direction=target) if shape == "line" else FrontPath(front, center=target)
        )
    except SimError as exc:
        raise SimConfigError(file, f"{key}.path.{shape}", value, str(exc).split(": ", 1)[-1]) from exc
    grasp = _vector(data, "grasp", file, key) if "grasp" in data else None
    params = read_params(MembraneParams, {k: data[k] for k in membrane if k in data}, file, key)
    return {"kind": kind, "path": front_path, "grasp": grasp, "params": params}


def parse_sim(data: object, file: str, key: str = "sim") -> SimConfig:
    """Validate a parsed `sim:` mapping; errors name the file and the key path."""
    top = _keys(
        data, file, key, ("seed", "world", "robot", "tip_sensor", "handle_sensor", "tissue", "phantom")
    )
    seed = top.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SimConfigError(file, f"{key}.seed", seed, "an integer >= 0")
    robot = _keys(
        top.get("robot", {}),
        file,
        f"{key}.robot",
        ("kind", "q", "tool", "max_tip_speed", "max_tip_angular_speed"),
    )
    kind = robot.get("kind", "steady_hand")
    if kind not in ROBOTS:
        raise SimConfigError(file, f"{key}.robot.kind", kind, f"one of {', '.join(ROBOTS)}")
    q = robot.get("q")
    if q is not None:
        if not isinstance(q, list) or not all(map(_number, q)):
            raise SimConfigError(file, f"{key}.robot.q", q, "a list of joint positions (m, rad)")
        q = np.array(q, dtype=float)
    tool = read_params(ToolParams, robot.get("tool"), file, f"{key}.robot.tool")
    speeds = _tip_speeds(robot, kind, tool, q, file, f"{key}.robot")
    phantom = top.get("phantom")
    if phantom is not None:
        phantom = dict(
            _keys(phantom, file, f"{key}.phantom", ("kind", "seed", "position", "collide"), ("kind",))
        )
        if not isinstance(phantom.get("collide", True), bool):
            raise SimConfigError(file, f"{key}.phantom.collide", phantom["collide"], "true or false")
        phantom.setdefault("collide", True)
        if phantom["kind"] not in ("sinus", "skull"):
            raise SimConfigError(file, f"{key}.phantom.kind", phantom["kind"], "one of sinus, skull")
        phantom.setdefault("seed", 0)
        phantom_seed = phantom["seed"]
        if isinstance(phantom_seed, bool) or not isinstance(phantom_seed, int) or phantom_seed < 0:
            raise SimConfigError(file, f"{key}.phantom.seed", phantom_seed, "an integer >= 0")
        phantom["position"] = _vector(phantom, "position", file, f"{key}.phantom", [0.0, 0.0, 0.0])
    return SimConfig(
        seed=seed,
        world=read_params(WorldParams, top.get("world"), file, f"{key}.world"),
        robot_kind=kind,
        q=q,
        tool=tool,
        tip_sensor=read_params(SensorParams, top.get("tip_sensor"), file, f"{key}.tip_sensor"),
        handle_sensor=_handle_sensor(top.get("handle_sensor"), file, f"{key}.handle_sensor"),
        tissue=_tissue(top.get("tissue"), file, f"{key}.tissue"),
        phantom=phantom,
        file=file,
        max_tip_speed=speeds[0],
        max_tip_angular_speed=speeds[1],
    )


def _handle_sensor(data: object, file: str, key: str) -> SensorParams:
    """The handle's sensor: a Nano17's range unless the file gives one."""
    params = read_params(SensorParams, data, file, key)
    if not (isinstance(data, dict) and "range" in data):
        params = dataclasses.replace(params, range=HANDLE_RANGE)
    return params


def _tip_speeds(
    robot: dict, kind: str, tool: ToolParams, q: np.ndarray | None, file: str, key: str
) -> tuple[float, float]:
    """The robot's tip speed bounds: its kind's defaults, or the file's, refused beyond what
    its joint speed limits reach at the start configuration (`reachable_tip_speed`)."""
    spec = TIP_SPEEDS[kind]
    start = _HOMES[kind] if q is None else q
    if len(start) != len(_HOMES[kind]):
        raise SimConfigError(
            file, f"{key}.q", start.tolist(), f"{len(_HOMES[kind])} joint positions ({kind})"
        )
    reach = reachable_tip_speed(_URDFS[kind](tool), start)
    bounds = []
    for name, default, reachable, unit in (
        ("max_tip_speed", spec.max_speed, reach[0], "m/s"),
        ("max_tip_angular_speed", spec.max_angular_speed, reach[1], "rad/s"),
    ):
        value = robot.get(name, default)
        if not _number(value) or value <= 0:
            raise SimConfigError(file, f"{key}.{name}", value, f"a speed > 0 ({unit})")
        if value > reachable * (1 + 1e-9):
            raise SimConfigError(
                file,
                f"{key}.{name}",
                value,
                f"at most {reachable:.4g} {unit}, the speed the {kind}'s joint speed limits reach"
                " in every direction at its start configuration",
            )
        bounds.append(float(value))
    return bounds[0], bounds[1]
