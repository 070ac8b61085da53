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
  tip_sensor:                  # per tool axis (docs/sensing.md): across the shaft and along it
    transverse: {noise: 0.00025, bias_drift: 0.0, quantization: 0.0, range: 0.02}
    axial: {noise: 0.002, bias_drift: 0.0, quantization: 0.0, range: 0.02}
    dropout_probability: 0.0   # sensor-wide, as spike_probability and spike_magnitude (N)
  handle_sensor: {transverse: {noise: 0.003125, range: 12.0}, axial: {noise: 0.003125, range: 17.0}}
  tissue:                      # absent or null: free space
    kind: slab                 # slab | sphere | membrane
    point: [0, 0, 0.139]       # slab: a point on the surface; normal: outward
    normal: [0, 0, 1]
    stiffness: 316.227766      # Hunt-Crossley k (N/m^n), exponent n, damping alpha (s/m)
  phantom: {kind: sinus, seed: 0, position: [0, 0, 0], collide: true}   # sinus | skull; optional
```
A membrane: `{kind: membrane, front: [x, y, z], path: {line: [dx, dy, dz]} | {circle: [cx, cy, cz]}
| {steer: [dx, dy, 0]} (a front that steers, sims/membrane_steer.py),
grasp: [x, y, z] (default: the tip at start), toe_tension, toe_stretch, toe_curvature,
adhesion_hard, adhesion_soft, soft_direction, tensile_strength, peel_viscosity, width,
substrate: {stiffness, exponent, damping, normal}}` (the substrate: a Hunt-Crossley half-space
through the front, retina defaults; docs/tissue.md, "The substrate").

Layers: `tissues: [entry, ...]` instead of `tissue: entry` (not both); their forces on the tip
add. An entry's optional `name` puts its channels under `tissue/<name>/` (docs/tissue.md,
"Layers"); two entries whose channels would be the same are refused.
A phantom's `port: {point, axis, radius}` opens its collision mesh where the tool enters
(`sims.phantoms.open_port`).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

import numpy as np

from core import schema as js
from core.config import Kinds, Reader
from sims.adhesion_field import MAX_PATCHES, AdhesionField, AdhesionFieldParams, AdhesionPatch
from sims.contact import HuntCrossleyParams, SlabContact, SphereContact, Substrate, SubstrateParams
from sims.errors import SimConfigError, SimError
from sims.membrane import FrontPath, MembraneParams, PeelableMembrane
from sims.membrane_steer import SteeringMembrane, SteerPath
from sims.needle_pad_spec import FIELDS as NEEDLE_PAD_FIELDS
from sims.needle_pad_spec import NeedlePadSpec, read_needle_pad
from sims.phantoms import (
    SINUS_COLLISION_SUBDIVISIONS,
    SINUS_FIDUCIALS,
    PortParams,
    load_into,
    open_port,
    sinus_cavity,
    skull_phantom,
)
from sims.registration import RegisteredPhantom, RegistrationParams, register_phantom
from sims.robots import (
    ARM_HOME,
    STEADY_HAND_HOME,
    TIP_SPEEDS,
    SlaveRobot,
    make_arm,
    make_steady_hand,
    reachable_tip_speed,
)
from sims.sensor import HANDLE_SENSOR, TIP_SENSOR, AxisParams, SensorModel, SensorParams
from sims.slave import SlaveSide
from sims.tissue import RESERVED_NAMES, Tissue, record_channel
from sims.urdf import ToolParams, iiwa_tool_urdf, steady_hand_urdf
from sims.world import World, WorldParams

ROBOTS = {"arm": make_arm, "steady_hand": make_steady_hand}
_URDFS = {"arm": iiwa_tool_urdf, "steady_hand": steady_hand_urdf}
_HOMES = {"arm": ARM_HOME, "steady_hand": STEADY_HAND_HOME}
_CONTACT = ("stiffness", "exponent", "damping")  # Hunt-Crossley keys of a slab or a sphere


def read_params(cls: type, data: object, file: str, key: str) -> object:
    """A frozen parameter dataclass from a mapping (`core.config.Reader.params`)."""
    return Reader(file).params(cls, data, key)


@dataclass(frozen=True)
class SlabSpec:
    """A compliant half-space: a point on its surface and its outward normal (m, world)."""

    point: np.ndarray
    normal: np.ndarray
    params: HuntCrossleyParams
    name: str | None = None

    records = ("contact",)

    def build(self, robot: SlaveRobot) -> SlabContact:
        return SlabContact(self.point, self.normal, self.params)

    def layers(self) -> tuple[HuntCrossleyParams, ...]:
        """The force laws the tip can press against (admission reads their stiffness)."""
        return (self.params,)


@dataclass(frozen=True)
class SphereSpec:
    """A compliant sphere: centre (m, world) and radius (m)."""

    center: np.ndarray
    radius: float
    params: HuntCrossleyParams
    name: str | None = None

    records = ("contact",)

    def build(self, robot: SlaveRobot) -> SphereContact:
        return SphereContact(self.center, self.radius, self.params)

    def layers(self) -> tuple[HuntCrossleyParams, ...]:
        return (self.params,)


@dataclass(frozen=True)
class SubstrateSpec:
    """The Hunt-Crossley half-space under a membrane: the plane through the front's start with
    outward unit `normal` (world), the path in it."""

    normal: np.ndarray
    params: SubstrateParams

    def build(self, front: np.ndarray) -> Substrate:
        return Substrate(front, self.normal, self.params)


@dataclass(frozen=True)
class MembraneSpec:
    """A peelable membrane: its front's path and the grasp point (m, world; None: the tip at
    start), and the substrate it lies on (None: none, the tip passes through at no force)."""

    path: FrontPath | SteerPath
    grasp: np.ndarray | None
    params: MembraneParams
    adhesion_field: AdhesionFieldParams | None = None
    substrate: SubstrateSpec | None = None
    name: str | None = None

    @property
    def records(self) -> tuple[str, ...]:
        return ("peel",) if self.substrate is None else ("peel", "substrate")

    def build(self, robot: SlaveRobot) -> PeelableMembrane:
        grasp = self.grasp if self.grasp is not None else robot.tip_point()
        field = None if self.adhesion_field is None else AdhesionField(self.adhesion_field)
        if isinstance(self.path, SteerPath):  # a front that steers (sims/membrane_steer.py)
            return SteeringMembrane(self.params, self.path, grasp, field)
        return PeelableMembrane(self.params, self.path, grasp, field)

    def layers(self) -> tuple[object, ...]:
        return (self.params,) if self.substrate is None else (self.params, self.substrate.params)


def build_tissues(specs: tuple[TissueSpec, ...], robot: SlaveRobot) -> tuple[Tissue, ...]:
    """The tissues of `specs`, in order, each named as its entry (a membrane's substrate after
    it). A tip may start inside a substrate, as inside a slab: it is pushed out from the first
    step."""
    tissues: list[Tissue] = []
    for spec in specs:
        tissue = spec.build(robot)
        tissue.name = spec.name
        tissues.append(tissue)
        if isinstance(spec, MembraneSpec) and spec.substrate is not None:
            substrate = spec.substrate.build(spec.path.start)
            substrate.name = spec.name
            tissues.append(substrate)
    return tuple(tissues)


TissueSpec = SlabSpec | SphereSpec | MembraneSpec | NeedlePadSpec


@dataclass(frozen=True)
class PhantomSpec:
    """A rigid phantom (sinus or skull) of a seed, offset by `position` (m, world); `collide`:
    loaded into the physics; `port`: where its collision mesh is open for the tool (world
    frame; None: closed)."""

    kind: str
    seed: int
    position: np.ndarray
    collide: bool
    port: PortParams | None = None


def _contact(reader: Reader, table: dict, key: str) -> HuntCrossleyParams:
    return reader.params(HuntCrossleyParams, {k: table[k] for k in _CONTACT if k in table}, key)


def _slab(reader: Reader, table: dict, key: str) -> SlabSpec:
    normal = reader.direction(table["normal"], f"{key}.normal")
    return SlabSpec(
        reader.vector(table["point"], f"{key}.point", unit="m"), normal, _contact(reader, table, key)
    )


def _sphere(reader: Reader, table: dict, key: str) -> SphereSpec:
    radius = reader.number(table["radius"], f"{key}.radius", positive=True, unit="m")
    center = reader.vector(table["center"], f"{key}.center", unit="m")
    return SphereSpec(center, radius, _contact(reader, table, key))


_MEMBRANE = tuple(f.name for f in dataclasses.fields(MembraneParams))


def _membrane(reader: Reader, table: dict, key: str) -> MembraneSpec:
    front = reader.vector(table["front"], f"{key}.front", unit="m")
    shape, value = reader.one_of(table["path"], f"{key}.path", ("line", "circle", "steer"))
    where = f"{key}.path.{shape}"
    if shape == "steer":
        return _steering(reader, table, key, front, value)
    # A line's direction: non-zero and of finite length, or normalising it yields NaN or zeros.
    target = reader.direction(value, where) if shape == "line" else reader.vector(value, where, unit="m")
    if shape == "circle":  # the radius is |front - center| by np.linalg.norm: its square must be finite
        with np.errstate(over="ignore"):
            squared = float((front - target) @ (front - target))
        if not 0 < squared < math.inf:
            raise reader.fail(where, value, f"a center off the front {front.tolist()}, nearer than 1e154 m")
    try:
        path = FrontPath(front, direction=target) if shape == "line" else FrontPath(front, center=target)
    except SimError as exc:
        raise reader.fail(f"{key}.path.{shape}", value, str(exc).split(": ", 1)[-1]) from exc
    return _membrane_rest(reader, table, key, front, path)


def _steering(reader: Reader, table: dict, key: str, front: np.ndarray, value: object) -> MembraneSpec:
    """`path: {steer: [dx, dy, 0]}`: a front that steers from that heading, in the horizontal
    plane through the front (sims/membrane_steer.py)."""
    where = f"{key}.path.steer"
    heading = reader.direction(value, where)
    if abs(float(heading[2])) > 1e-9 * float(np.linalg.norm(heading)):
        raise reader.fail(
            where, value, "a heading in the horizontal plane [dx, dy, 0]: the front steers in it"
        )
    return _membrane_rest(reader, table, key, front, SteerPath(front, heading))


def _membrane_rest(
    reader: Reader, table: dict, key: str, front: np.ndarray, path: FrontPath | SteerPath
) -> MembraneSpec:
    """A membrane's keys after its path: grasp, the law, the adhesion field, the substrate."""
    grasp = reader.vector(table["grasp"], f"{key}.grasp", unit="m") if "grasp" in table else None
    params = reader.params(MembraneParams, {k: table[k] for k in _MEMBRANE if k in table}, key)
    field = (
        _adhesion_field(reader, table["adhesion_field"], f"{key}.adhesion_field")
        if "adhesion_field" in table
        else None
    )
    substrate = None
    if table.get("substrate") is not None:  # absent or null: none
        substrate = _substrate(reader, table["substrate"], f"{key}.substrate", path)
        if grasp is not None and substrate.normal @ (grasp - front) < 0.0:
            raise reader.fail(
                f"{key}.grasp",
                table["grasp"],
                "a grasp on the substrate's outward side (normal), not under it",
            )
    return MembraneSpec(path, grasp, params, field, substrate)


_SUBSTRATE = tuple(f.name for f in dataclasses.fields(SubstrateParams))
_UP = [0.0, 0.0, 1.0]


def _substrate(reader: Reader, value: object, key: str, path: FrontPath | SteerPath) -> SubstrateSpec:
    """`{stiffness, exponent, damping, normal}`: the half-space through the front, its outward
    normal perpendicular to a line path (the path lies in its plane) or, for a circle, vertical
    (`FrontPath` turns a circle in the horizontal plane through the front)."""
    table = reader.mapping(value, key, (), (*_SUBSTRATE, "normal"), none_is_empty=True)
    given = table.get("normal", _UP)
    normal = reader.direction(given, f"{key}.normal")
    normal = normal / np.linalg.norm(normal)
    turning = path.center is not None or isinstance(path, SteerPath)  # in the horizontal plane
    if not turning and abs(float(normal @ path.direction)) > 1e-9:
        along = [round(float(v), 6) for v in path.direction]
        raise reader.fail(
            f"{key}.normal", given, f"a normal perpendicular to the path's line {along} (the path lies on it)"
        )
    if turning and abs(abs(float(normal[2])) - 1.0) > 1e-9:
        raise reader.fail(
            f"{key}.normal",
            given,
            "[0, 0, 1] or [0, 0, -1]: a circle or steering path turns in the horizontal plane"
            " through the front, the substrate's",
        )
    params = reader.params(SubstrateParams, {k: table[k] for k in _SUBSTRATE if k in table}, key)
    return SubstrateSpec(normal, params)


def _substrate_schema() -> js.Schema:
    schema = js.params(SubstrateParams, note="The Hunt-Crossley half-space under the membrane (null: none).")
    schema["properties"]["normal"] = js.direction(
        "Outward, through the front: perpendicular to a line path, vertical for a circle or a steering front."
        " Default [0, 0, 1]."
    )
    return schema


_FIELD_KEYS = tuple(f.name for f in dataclasses.fields(AdhesionFieldParams))


def _adhesion_field(reader: Reader, value: object, key: str) -> AdhesionFieldParams:
    """`{cv, correlation_length, seed, extent, patches: [{position, length, factor}]}`."""
    table = reader.mapping(value, key, (), _FIELD_KEYS, none_is_empty=True)
    entries = reader.sequence(
        table.get("patches", []), f"{key}.patches", "patches {position, length, factor}"
    )
    if len(entries) > MAX_PATCHES:
        raise reader.fail(f"{key}.patches", f"{len(entries)} patches", f"at most {MAX_PATCHES}")
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict):  # null would read as a default patch
            raise reader.fail(f"{key}.patches[{i}]", entry, "a mapping {position, length, factor}")
    patches = tuple(
        reader.params(AdhesionPatch, entry, f"{key}.patches[{i}]") for i, entry in enumerate(entries)
    )
    rest = {name: table[name] for name in _FIELD_KEYS if name in table and name != "patches"}
    return reader.params(AdhesionFieldParams, rest, key, overrides={"patches": patches})


def _adhesion_field_schema() -> js.Schema:
    schema = js.params(AdhesionFieldParams)
    schema["properties"]["patches"] = {
        "type": "array",
        "items": js.params(AdhesionPatch),
        "default": [],
        "description": "Strong (factor > 1) or weak patches along the path.",
    }
    return schema


def _fields(cls: type) -> dict[str, js.Schema]:
    """The schemas of a parameter dataclass's fields (keys of a tissue entry)."""
    return js.params(cls)["properties"]


_PATH = {
    "line": js.direction("The front peels along it."),
    "circle": js.vector(unit="m; the center"),
    "steer": js.direction("The initial heading [dx, dy, 0]: the front steers from it (docs/tissue.md)."),
}
_NAME = js.string("Optional: the entry's channels go under tissue/<name>/ (lower case, digits, _).")
TISSUES = Kinds("tissue", ("kind",), ("name",), {"name": _NAME})
TISSUES.add(
    "slab",
    _slab,
    ("point", "normal"),
    fields={
        "point": js.vector(unit="m", note="A point on the surface."),
        "normal": js.direction("Outward."),
        **_fields(HuntCrossleyParams),
    },
)
TISSUES.add(
    "sphere",
    _sphere,
    ("center", "radius"),
    fields={
        "center": js.vector(unit="m"),
        "radius": js.number(positive=True, unit="m"),
        **_fields(HuntCrossleyParams),
    },
)
TISSUES.add(
    "membrane",
    _membrane,
    ("front", "path"),
    fields={
        "front": js.vector(unit="m"),
        "path": js.one_key(
            _PATH, "The front's path: along a line, about a center (off the front), or steering."
        ),
        "grasp": js.vector(unit="m", note="Default: the tip at start."),
        "adhesion_field": _adhesion_field_schema(),
        "substrate": _substrate_schema(),
        **_fields(MembraneParams),  # not described: tensile_strength above both adhesions
    },
)

# The suturing pad (issue 16, part 1: docs/study_suturing.md).
TISSUES.add("needle_pad", read_needle_pad, ("point", "normal", "entry", "exit"), fields=NEEDLE_PAD_FIELDS)


def _phantom(reader: Reader, table: dict, key: str) -> PhantomSpec:
    return PhantomSpec(
        table["kind"],
        reader.integer(table.get("seed", 0), f"{key}.seed", minimum=0),
        reader.vector(table.get("position", [0.0, 0.0, 0.0]), f"{key}.position", unit="m"),
        reader.boolean(table.get("collide", True), f"{key}.collide"),
        None if table.get("port") is None else _port(reader, table["port"], f"{key}.port"),
    )


def _port(reader: Reader, value: object, key: str) -> PortParams:
    """`{point, axis, radius}`: the opening in the collision mesh (world frame, m)."""
    table = reader.mapping(value, key, ("point", "radius"), ("axis",))
    point = reader.vector(table["point"], f"{key}.point", unit="m")
    axis = reader.direction(table.get("axis", _UP), f"{key}.axis")
    radius = reader.number(table["radius"], f"{key}.radius", positive=True, unit="m")
    return PortParams(tuple(point.tolist()), tuple((axis / np.linalg.norm(axis)).tolist()), radius)


_PHANTOM = {
    "seed": js.integer(minimum=0),
    "position": js.vector(unit="m", note="The phantom's offset (world)."),
    "collide": js.boolean("Loaded into the physics (default true)."),
    "port": js.nullable(
        js.mapping(
            {
                "point": js.vector(unit="m", note="On the port's axis, inside the phantom (world)."),
                "axis": js.direction("Out through the opening. Default [0, 0, 1]."),
                "radius": js.number(positive=True, unit="m", note="Of the opening about the axis."),
            },
            ("point", "radius"),
        )
    ),
}
PHANTOMS = Kinds("phantom")
PHANTOMS.add("sinus", _phantom, fields=_PHANTOM)
PHANTOMS.add("skull", _phantom, fields=_PHANTOM)


@dataclass(frozen=True)
class SimConfig:
    seed: int
    world: WorldParams
    robot_kind: str
    q: np.ndarray | None
    tool: ToolParams
    tip_sensor: SensorParams
    handle_sensor: SensorParams
    tissues: tuple[TissueSpec, ...]
    phantom: PhantomSpec | None
    file: str = "<config>"
    max_tip_speed: float = TIP_SPEEDS["steady_hand"].max_speed  # m/s
    max_tip_angular_speed: float = TIP_SPEEDS["steady_hand"].max_angular_speed  # rad/s
    registration: RegistrationParams | None = None

    def build(self, hold=None) -> SlaveSide:
        """World, robot, sensors, tissue and phantom, ready to step; `hold(world, tool)`: what
        holds the tool instead of the configured robot (freehand: the hand, sims/freehand_tool.py)."""
        world = World(self.world)
        robot = ROBOTS[self.robot_kind](world, self.tool, self.q) if hold is None else hold(world, self.tool)
        tip_seed, handle_seed = np.random.SeedSequence(self.seed).spawn(2)
        tip_sensor = SensorModel(self.tip_sensor, int(tip_seed.generate_state(1)[0]), world.timestep)
        handle_sensor = SensorModel(self.handle_sensor, int(handle_seed.generate_state(1)[0]), world.timestep)
        body = None
        if self.phantom is not None and self.phantom.collide:
            body = load_into(world, self.collision_mesh(), tuple(self.phantom.position))
            self._check_start_clear(world, robot, body)
        side = SlaveSide(world, robot, build_tissues(self.tissues, robot), tip_sensor, handle_sensor)
        side.phantom_body = body
        return side

    def _check_start_clear(self, world: World, robot, body: int) -> None:
        """A colliding phantom must not cross the tool where it starts: the physics would push
        it out at once, with a force of newtons (a port missing or misplaced). Refused before
        the run, the world closed."""
        overlaps = world.client.getClosestPoints(robot.body, body, 0.0)
        moving = [point for point in overlaps if point[3] >= 0 or not robot.fixed_base]  # linkIndexA
        depth = min((point[8] for point in moving), default=0.0)  # contactDistance: < 0 inside
        if depth < 0.0:
            world.close()
            port = self.phantom.port
            raise SimConfigError(
                self.file,
                "sim.phantom.port" if port is not None else "sim.phantom.collide",
                port if port is not None else True,
                f"a phantom clear of the tool at its start pose: its collision mesh crosses the tool"
                f" by {-depth * 1e3:.3g} mm (open a port where the shaft enters, or collide: false)",
            )

    @property
    def tissue(self) -> TissueSpec | None:
        """The one tissue entry (None: none); refused with several (read `tissues`)."""
        if len(self.tissues) > 1:
            raise AttributeError(f"{len(self.tissues)} tissues: read SimConfig.tissues")
        return self.tissues[0] if self.tissues else None

    def collision_mesh(self):
        """The phantom's mesh as the physics loads it (its own frame), open at the port if it has
        one; the sinus's at `SINUS_COLLISION_SUBDIVISIONS` (the full one made each step cost
        1-6 ms of narrowphase against the shaft's box)."""
        phantom = self.phantom
        if phantom.kind == "sinus":
            mesh = sinus_cavity(phantom.seed, subdivisions=SINUS_COLLISION_SUBDIVISIONS)
        else:
            mesh = self.phantom_mesh()
        port = phantom.port
        if port is None:
            return mesh
        offset = np.asarray(self.phantom.position, dtype=float)
        return open_port(mesh, np.asarray(port.point) - offset, np.asarray(port.axis), port.radius)

    def phantom_geometry(self) -> dict[str, np.ndarray] | None:
        """The phantom in world coordinates: vertices, triangles and (skull) wire, fiducials."""
        if self.phantom is None:
            return None
        offset = np.asarray(self.phantom.position, dtype=float)
        if self.phantom.kind == "sinus":
            mesh = sinus_cavity(self.phantom.seed)
            fiducials = SINUS_FIDUCIALS + offset
            return {"vertices": mesh.vertices + offset, "triangles": mesh.triangles, "fiducials": fiducials}
        skull = skull_phantom(self.phantom.seed)
        return {
            "vertices": skull.mesh.vertices + offset,
            "triangles": skull.mesh.triangles,
            "wire": skull.wire + offset,
            "fiducials": skull.fiducials + offset,
        }

    def known_phantom(self, geometry: dict[str, np.ndarray] | None) -> RegisteredPhantom | None:
        """The phantom as the controller knows it: `geometry` (the true one) registered through
        its fiducials (sims/registration.py), or None without a registration."""
        if self.registration is None:
            return None
        if geometry is None:  # a needle pad's fiducials (the suture: sims/needle_pad_spec.py)
            pads = [t for t in self.tissues if isinstance(t, NeedlePadSpec) and t.fiducials is not None]
            return pads[0].registered(self.registration) if pads else None
        return register_phantom(geometry, self.registration)

    def phantom_mesh(self):
        if self.phantom is None:
            return None
        if self.phantom.kind == "sinus":
            return sinus_cavity(self.phantom.seed)
        return skull_phantom(self.phantom.seed).mesh


def parse_sim(data: object, file: str, key: str = "sim") -> SimConfig:
    """Validate a parsed `sim:` mapping; errors name the file and the key path."""
    reader = Reader(file)
    top = reader.mapping(
        data,
        key,
        (),
        (
            "seed",
            "world",
            "robot",
            "tip_sensor",
            "handle_sensor",
            "tissue",
            "tissues",
            "phantom",
            "registration",
        ),
    )
    seed = reader.integer(top.get("seed", 0), f"{key}.seed", minimum=0)
    where = f"{key}.robot"
    robot = reader.mapping(
        top.get("robot", {}), where, (), ("kind", "q", "tool", "max_tip_speed", "max_tip_angular_speed")
    )
    kind = reader.enum(robot.get("kind", "steady_hand"), f"{where}.kind", tuple(ROBOTS))
    home = _HOMES[kind]
    q = robot.get("q")
    if q is not None:
        q = reader.vector(q, f"{where}.q", len(home), unit=f"joint positions of the {kind}, m and rad")
    tool = reader.params(ToolParams, robot.get("tool"), f"{where}.tool")
    speeds = _tip_speeds(reader, robot, kind, tool, home if q is None else q, where)
    phantom = top.get("phantom")
    return SimConfig(
        seed=seed,
        world=reader.params(WorldParams, top.get("world"), f"{key}.world"),
        robot_kind=kind,
        q=q,
        tool=tool,
        tip_sensor=read_sensor(reader, top.get("tip_sensor"), f"{key}.tip_sensor", TIP_SENSOR),
        handle_sensor=read_sensor(reader, top.get("handle_sensor"), f"{key}.handle_sensor", HANDLE_SENSOR),
        tissues=_tissues(reader, top, key),
        phantom=None if phantom is None else PHANTOMS.read(reader, phantom, f"{key}.phantom"),
        file=file,
        max_tip_speed=speeds[0],
        max_tip_angular_speed=speeds[1],
        registration=_registration(reader, top, key),
    )


def _tissues(reader: Reader, top: dict, key: str) -> tuple[TissueSpec, ...]:
    """`tissue: entry` (one; null: none) or `tissues: [entry, ...]`, not both; every entry's
    channels distinct (an entry's `name` places them)."""
    if "tissue" in top and "tissues" in top:
        raise reader.fail(
            f"{key}.tissues", top["tissues"], f"either {key}.tissue (one) or {key}.tissues (a list), not both"
        )
    if "tissues" not in top:
        single = top.get("tissue")
        return () if single is None else (_tissue(reader, single, f"{key}.tissue"),)
    entries = reader.sequence(top["tissues"], f"{key}.tissues", "tissue entries {kind, ...}")
    specs = tuple(_tissue(reader, entry, f"{key}.tissues[{i}]") for i, entry in enumerate(entries))
    seen: dict[str, int] = {}
    for i, spec in enumerate(specs):
        for record in spec.records:
            channel = record_channel(spec.name, record)
            if channel in seen:
                raise reader.fail(
                    f"{key}.tissues[{i}].name",
                    spec.name,
                    f"a name no other entry has: its channel {channel} is also entry {seen[channel]}'s"
                    f" (give each a distinct `name:`, its channels then go under tissue/<name>/)",
                )
            seen[channel] = i
    return specs


def _tissue(reader: Reader, entry: object, key: str) -> TissueSpec:
    spec = TISSUES.read(reader, entry, key)
    name = entry.get("name") if isinstance(entry, dict) else None
    if name is None:
        return spec
    name = reader.string(name, f"{key}.name")
    if not re.fullmatch(r"[a-z][a-z0-9_]*", name) or name in RESERVED_NAMES:
        raise reader.fail(
            f"{key}.name",
            name,
            "lower-case letters, digits and _, starting with a letter (a channel path part), and not"
            f" one of {', '.join(RESERVED_NAMES)}",
        )
    return dataclasses.replace(spec, name=name)


def _registration(reader: Reader, top: dict, key: str) -> RegistrationParams | None:
    """`registration: {fiducial_error, seed}`: only for a phantom with fiducials (the skull, the
    sinus) or a needle_pad tissue with fiducials (the suture)."""
    if top.get("registration") is None:  # absent or null: no registration, as a null phantom
        return None
    params = reader.params(RegistrationParams, top["registration"], f"{key}.registration")
    phantom = top.get("phantom")
    tissues = top.get("tissues") or [top.get("tissue")]
    pad = any(isinstance(t, dict) and t.get("kind") == "needle_pad" and t.get("fiducials") for t in tissues)
    if not (isinstance(phantom, dict) and phantom.get("kind") in ("skull", "sinus")) and not pad:
        raise reader.fail(
            f"{key}.registration",
            top["registration"],
            "a skull or sinus phantom or a needle_pad with fiducials (the ones with fiducials)",
        )
    return params


_AXIS_KEYS = tuple(f.name for f in dataclasses.fields(AxisParams))
_WIDE_KEYS = ("dropout_probability", "spike_probability", "spike_magnitude")


def read_sensor(reader: Reader, data: object, key: str, base: SensorParams) -> SensorParams:
    """A force sensor: `transverse` and `axial` sub-mappings of `AxisParams` keys, the
    sensor-wide keys beside them, each default `base`'s. A flat axis key (`noise: 0.001`)
    means both axes; the same key both flat and in an axis' mapping is refused."""
    table = reader.mapping(
        data, key, (), (*_AXIS_KEYS, "transverse", "axial", *_WIDE_KEYS), none_is_empty=True
    )
    both = {name: table[name] for name in _AXIS_KEYS if name in table}
    reader.params(AxisParams, both, key)  # a bad flat value is reported at its own key
    axes = {}
    for axis in ("transverse", "axial"):
        own = reader.mapping(table.get(axis), f"{key}.{axis}", (), _AXIS_KEYS, none_is_empty=True)
        for name in own:
            if name in both:
                raise reader.fail(
                    f"{key}.{axis}.{name}",
                    own[name],
                    f"no {name} here: {key}.{name} already sets it on both axes (give it flat or per axis)",
                )
        default = getattr(base, axis)
        merged = {**both, **own}
        # Read against the base's own values, so a key left out keeps the sensor's default.
        overrides = {name: getattr(default, name) for name in _AXIS_KEYS if name not in merged}
        axes[axis] = reader.params(AxisParams, merged, f"{key}.{axis}" if own else key, overrides)
    wide = {name: table[name] for name in _WIDE_KEYS if name in table}
    return reader.params(SensorParams, wide, key, axes)


def sensor_schema(base: SensorParams, what: str) -> js.Schema:
    """`read_sensor`'s keys: the axes' sub-mappings (defaults `base`'s), the flat axis keys
    (both axes) and the sensor-wide ones."""
    wide = _fields(SensorParams)  # its axes' entries are replaced below
    flat = js.params(AxisParams)["properties"]
    for name in flat:
        flat[name] = {k: v for k, v in flat[name].items() if k != "default"}
        flat[name]["description"] = f"{flat[name].get('description', '')} Both axes.".strip()
    properties = {
        "transverse": js.params(
            AxisParams, defaults=dataclasses.asdict(base.transverse), note="Tool x, y: across the shaft."
        ),
        "axial": js.params(
            AxisParams, defaults=dataclasses.asdict(base.axial), note="Tool z: along the shaft."
        ),
        **flat,
        **{name: wide[name] for name in _WIDE_KEYS},
    }
    return js.mapping(properties, note=f"{what}, in the tool frame (docs/sensing.md).", null=True)


def _tip_speeds(
    reader: Reader, robot: dict, kind: str, tool: ToolParams, start: np.ndarray, key: str
) -> tuple[float, float]:
    """The robot's tip speed bounds: its kind's defaults, or the file's, refused beyond what
    its joint speed limits reach at the start configuration (`reachable_tip_speed`)."""
    spec = TIP_SPEEDS[kind]
    reach = reachable_tip_speed(_URDFS[kind](tool), start)
    bounds = []
    for name, default, reachable, unit in (
        ("max_tip_speed", spec.max_speed, reach[0], "m/s"),
        ("max_tip_angular_speed", spec.max_angular_speed, reach[1], "rad/s"),
    ):
        value = reader.number(robot.get(name, default), f"{key}.{name}", positive=True, unit=unit)
        if value > reachable * (1 + 1e-9):
            raise reader.fail(
                f"{key}.{name}",
                value,
                f"at most {reachable:.4g} {unit}, the speed the {kind}'s joint speed limits reach"
                " in every direction at its start configuration",
            )
        bounds.append(value)
    return bounds[0], bounds[1]


def _robot_schema() -> js.Schema:
    """`sim.robot`; the length of `q` follows the kind (if/then), the tip speed bounds' upper
    limit (what the joints reach at the start) is the loader's alone."""
    speed = "> 0; default by kind; at most what the joint speed limits reach at the start."
    robot = js.mapping(
        {
            "kind": js.enum(tuple(ROBOTS), "Default: steady_hand."),
            "q": {"type": ["array", "null"], "items": {"type": "number"}, "description": "Start (m / rad)."},
            "tool": js.params(ToolParams),
            "max_tip_speed": js.number(positive=True, unit="m/s", note=speed),
            "max_tip_angular_speed": js.number(positive=True, unit="rad/s", note=speed),
        }
    )
    robot["allOf"] = [
        {
            "if": {
                "properties": {"kind": {"const": kind}},
                **({} if kind == "steady_hand" else {"required": ["kind"]}),
            },
            "then": {"properties": {"q": {"minItems": len(home), "maxItems": len(home)}}},
        }
        for kind, home in _HOMES.items()
    ]
    return robot


def schema() -> js.Schema:
    """The JSON Schema of a `sim:` section (null: the defaults)."""
    return js.mapping(
        {
            "seed": js.integer(minimum=0, note="Sensor noise streams."),
            "world": js.params(WorldParams),
            "robot": _robot_schema(),
            "tip_sensor": sensor_schema(TIP_SENSOR, "The tip's FBG force sensor"),
            "handle_sensor": sensor_schema(HANDLE_SENSOR, "The handle's 6-axis sensor (an ATI Nano17)"),
            "tissue": js.nullable(TISSUES.schema()),
            "tissues": {
                "type": "array",
                "items": TISSUES.schema(),
                "description": "Layers: several tissues, their forces added (not with tissue:).",
            },
            "phantom": js.nullable(PHANTOMS.schema()),
            "registration": js.params(
                RegistrationParams,
                note="The controller knows the skull phantom, or a needle pad with fiducials, through a"
                " registration (null: none).",
            ),
        },
        null=True,
    )


__all__ = [
    "PHANTOMS",
    "TISSUES",
    "MembraneSpec",
    "PhantomSpec",
    "SimConfig",
    "SimConfigError",
    "SlabSpec",
    "SphereSpec",
    "SubstrateSpec",
    "build_tissues",
    "parse_sim",
]
