"""The `controller:` section of a session file, validated, and the controller built from it.

```yaml
controller:
  solver: daqp                  # daqp (default, exact, fastest) | quadprog | osqp
  solver_settings: {}           # passed to the solver (osqp: eps_abs, eps_rel, ...)
  limit_gain: 1.0               # share of the distance to a joint limit one cycle may cover
  objectives:                   # each optional; weights per m, per rad
    tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}
    joint_motion: {weight: 0.01}
    keep_tool_direction: {direction: [0, 0, -1], weight: 0.1}
    joint_limits: {gain: 0.01, weight: 0.001}
    singularity: {threshold: 0.001, max_weight: 0.05}
  constraints:                  # each: kind, name, optional soft: {cost, slack_limit}
    - {kind: boundary_planes, name: floor, points: [[0, 0, 0.1]], normals: [[0, 0, 1]],
       margin: 0.0, shaft_points: [0.0, 0.005]}
    - {kind: sphere, name: workspace, center: [0, 0, 0.14], radius: 0.003, latitudes: 4, longitudes: 4}
    - {kind: point, name: hold, point: [0, 0, 0.14], tolerance: 1.0e-6}
    - {kind: line, name: insertion, point: [0, 0, 0.14], direction: [0, 0, 1], tolerance: 1.0e-6}
    - {kind: curve, name: wire, points: [[0, 0, 0.14], [0.01, 0, 0.14]], tolerance: 1.0e-6}
    - {kind: plane, name: slab, point: [0, 0, 0.14], normal: [0, 0, 1], tolerance: 1.0e-6}
    - {kind: rotation_axis, name: spin, axis: [0, 0, 1], tolerance: 1.0e-6}
    - {kind: rcm, name: trocar, port: [0, 0, 0.16], tolerance: 0.0005, shaft_length: 0.03}
```
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
import qpsolvers

from core import schema as js
from core.config import ConfigError, Kinds, Reader
from teleop.controller.constraints import (
    BoundaryPlanes,
    Constraint,
    MoveAlongCurve,
    MoveAlongLine,
    RemoteCenterOfMotion,
    RotateAboutLine,
    Softness,
    StayOnPlane,
    StayOnPoint,
    StayWithinSphere,
)
from teleop.controller.controller import ConstrainedController
from teleop.controller.objectives import (
    JointMotion,
    KeepToolDirection,
    SingularityRegularization,
    StayFromJointLimits,
    TipTracking,
)

# A malformed `controller:` section: the project's one config error, under this package's name.
ControllerConfigError = ConfigError


@dataclass(frozen=True)
class PhantomConstraint:
    """A constraint on the phantom's geometry: the skull's wire (a curve `offset` m outside it)
    or the mesh's walls (anatomy boundaries)."""

    kind: str
    name: str
    params: dict
    soft: Softness | None

    def resolve(self, geometry: dict[str, np.ndarray]) -> Constraint:
        if self.kind == "phantom_wire":
            wire = geometry["wire"]
            centre = geometry["vertices"].mean(axis=0)
            outward = (wire - centre) / np.linalg.norm(wire - centre, axis=1, keepdims=True)
            return MoveAlongCurve(
                self.name, wire + self.params["offset"] * outward, self.params["tolerance"], self.soft
            )
        from teleop.controller.constraints.anatomy import MeshBoundary

        # geometry["cut"]: the port's plane, where the mesh is open (teleop/session/anatomy.py)
        return MeshBoundary(
            self.name,
            geometry["vertices"],
            geometry["triangles"],
            soft=self.soft,
            cut=geometry.get("cut"),
            mesh=geometry.get("mesh"),
            port_radius=geometry.get("port_radius"),
            **self.params,
        )


def _tolerance(reader: Reader, table: dict, key: str) -> float:
    return reader.number(table.get("tolerance", 1e-6), f"{key}.tolerance", minimum=0.0)


def _phantom_wire(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    offset = reader.number(table.get("offset", 0.003), f"{key}.offset")
    return PhantomConstraint(
        "phantom_wire", name, {"tolerance": _tolerance(reader, table, key), "offset": offset}, soft
    )


def _phantom_boundary(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    params = {
        "shaft_length": reader.number(table["shaft_length"], f"{key}.shaft_length", positive=True),
        "threshold": reader.number(table.get("threshold", 0.002), f"{key}.threshold", positive=True),
        "margin": reader.number(table.get("margin", 0.0005), f"{key}.margin", minimum=0.0),
        "max_rows": reader.integer(table.get("max_rows", 32), f"{key}.max_rows", minimum=1),
    }
    return PhantomConstraint("phantom_boundary", name, params, soft)


def _boundary_planes(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    points = reader.points(table["points"], f"{key}.points")
    normals = reader.points(table["normals"], f"{key}.normals", len(points))
    with np.errstate(over="ignore"):  # a square overflowing to inf would normalise to zeros
        squared = np.einsum("ij,ij->i", normals, normals)
    if not np.all((squared >= 1e-24) & (squared < np.inf)):
        raise reader.fail(f"{key}.normals", table["normals"], "non-zero directions of finite length")
    shaft = table.get("shaft_points", [0.0])
    if not isinstance(shaft, list) or not shaft:
        raise reader.fail(f"{key}.shaft_points", shaft, "a list of distances >= 0 behind the tip (m)")
    shaft = tuple(reader.number(v, f"{key}.shaft_points[{i}]", minimum=0.0) for i, v in enumerate(shaft))
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    margin = reader.number(table.get("margin", 0.0), f"{key}.margin")
    return BoundaryPlanes(name, points, normals, margin, shaft, soft)


def _sphere(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    resolution = [
        reader.integer(table.get(f, 4), f"{key}.{f}", minimum=2) for f in ("latitudes", "longitudes")
    ]
    radius = reader.number(table["radius"], f"{key}.radius", positive=True)
    return StayWithinSphere(name, reader.vector(table["center"], f"{key}.center"), radius, *resolution, soft)


def _point(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    return StayOnPoint(
        name, reader.vector(table["point"], f"{key}.point"), _tolerance(reader, table, key), soft
    )


def _line(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    point = reader.vector(table["point"], f"{key}.point")
    direction = reader.direction(table["direction"], f"{key}.direction")
    return MoveAlongLine(name, point, direction, _tolerance(reader, table, key), soft)


def _curve(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    points = reader.points(table["points"], f"{key}.points")
    if len(points) < 2:
        raise reader.fail(f"{key}.points", table["points"], "at least 2 points")
    return MoveAlongCurve(name, points, _tolerance(reader, table, key), soft)


def _plane(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    point = reader.vector(table["point"], f"{key}.point")
    normal = reader.direction(table["normal"], f"{key}.normal")
    return StayOnPlane(name, point, normal, _tolerance(reader, table, key), soft)


def _rotation_axis(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    axis = reader.direction(table["axis"], f"{key}.axis")
    return RotateAboutLine(name, axis, _tolerance(reader, table, key), soft)


def _rcm(reader: Reader, table: dict, key: str, name: str, soft: Softness | None):
    return RemoteCenterOfMotion(
        name,
        reader.vector(table["port"], f"{key}.port"),
        reader.number(table["tolerance"], f"{key}.tolerance", positive=True),
        reader.number(table["shaft_length"], f"{key}.shaft_length", positive=True),
        soft,
    )


def _tolerance_schema(unit: str = "m") -> js.Schema:
    return {**js.number(minimum=0.0, unit=unit), "default": 1e-6}


_POINT = js.vector(unit="m")
_SOFT = js.nullable(
    js.mapping(
        {"cost": js.number(positive=True), "slack_limit": js.number(positive=True, note="Default: none.")},
        ("cost",),
        note="A soft constraint: its violation costs `cost` per unit, up to `slack_limit`.",
    )
)
# kind -> builder(reader, table, key, name, soft), the keys' schemas (optional keys: those not
# required) beyond the common ones.
CONSTRAINTS = Kinds("constraint", ("kind", "name"), ("soft",), {"name": js.string("Unique."), "soft": _SOFT})
CONSTRAINTS.add(
    "boundary_planes",
    _boundary_planes,
    ("points", "normals"),
    fields={
        "points": js.points(note="A point of each plane."),
        "normals": js.points(unit="", note="Each plane's allowed side, as many as the points, non-zero."),
        "margin": js.number(unit="m"),
        "shaft_points": {
            "type": "array",
            "items": js.number(minimum=0.0),
            "minItems": 1,
            "description": "Distances behind the tip kept inside (m).",
        },
    },
)
CONSTRAINTS.add(
    "sphere",
    _sphere,
    ("center", "radius"),
    fields={
        "center": _POINT,
        "radius": js.number(positive=True, unit="m"),
        "latitudes": js.integer(minimum=2),
        "longitudes": js.integer(minimum=2),
    },
)
CONSTRAINTS.add("point", _point, ("point",), fields={"point": _POINT, "tolerance": _tolerance_schema()})
CONSTRAINTS.add(
    "line",
    _line,
    ("point", "direction"),
    fields={"point": _POINT, "direction": js.direction(), "tolerance": _tolerance_schema()},
)
CONSTRAINTS.add(
    "curve",
    _curve,
    ("points",),
    fields={"points": js.points(min_items=2), "tolerance": _tolerance_schema()},
)
CONSTRAINTS.add(
    "plane",
    _plane,
    ("point", "normal"),
    fields={"point": _POINT, "normal": js.direction(), "tolerance": _tolerance_schema()},
)
CONSTRAINTS.add(
    "rotation_axis",
    _rotation_axis,
    ("axis",),
    fields={"axis": js.direction(), "tolerance": _tolerance_schema("rad")},
)
CONSTRAINTS.add(
    "rcm",
    _rcm,
    ("port", "tolerance", "shaft_length"),
    fields={
        "port": _POINT,
        "tolerance": js.number(positive=True, unit="m"),
        "shaft_length": js.number(positive=True, unit="m"),
    },
)
# Geometry from the session's phantom (resolved when the session builds the controller):
CONSTRAINTS.add(
    "phantom_wire",
    _phantom_wire,
    fields={
        "tolerance": _tolerance_schema(),
        "offset": {**js.number(unit="m", note="Outside the skull's wire."), "default": 0.003},
    },
)
CONSTRAINTS.add(
    "phantom_boundary",
    _phantom_boundary,
    ("shaft_length",),
    fields={
        "shaft_length": js.number(positive=True, unit="m"),
        "threshold": {**js.number(positive=True, unit="m"), "default": 0.002},
        "margin": {**js.number(minimum=0.0, unit="m"), "default": 0.0005},
        "max_rows": {**js.integer(minimum=1), "default": 32},
    },
)


def _constraint(reader: Reader, entry: object, key: str) -> Constraint | PhantomConstraint:
    kind, table = CONSTRAINTS.table(reader, entry, key)
    name = reader.string(table["name"], f"{key}.name")
    soft = None
    if table.get("soft") is not None:
        soft_table = reader.mapping(table["soft"], f"{key}.soft", ("cost",), ("slack_limit",))
        soft = Softness(
            reader.number(soft_table["cost"], f"{key}.soft.cost", positive=True),
            reader.number(soft_table["slack_limit"], f"{key}.soft.slack_limit", positive=True)
            if "slack_limit" in soft_table
            else math.inf,
        )
    return kind.build(reader, table, key, name, soft)


@dataclass(frozen=True)
class ControllerConfig:
    solver: str
    solver_settings: dict[str, Any]
    limit_gain: float
    objectives: dict[str, dict[str, Any]]
    constraints: tuple[Constraint | PhantomConstraint, ...]

    def needs_phantom(self) -> set[str]:
        return {c.kind for c in self.constraints if isinstance(c, PhantomConstraint)}

    def build(
        self,
        model: pin.Model,
        tip_frame: int,
        dt: float,
        phantom: dict[str, np.ndarray] | None = None,
        extra: tuple = (),
    ) -> ConstrainedController:
        """The controller, owning the declared objectives and constraints; `dt` (s) its period;
        `extra`: constraints built elsewhere (a task's phases), after the declared ones."""
        spec = self.objectives
        objectives: list = []
        if "tip_tracking" in spec:
            objectives.append(TipTracking(**spec["tip_tracking"]))
        if "keep_tool_direction" in spec:
            objectives.append(KeepToolDirection(**spec["keep_tool_direction"]))
        if "joint_motion" in spec:
            objectives.append(JointMotion(**spec["joint_motion"]))
        if "joint_limits" in spec:
            lower, upper = model.lowerPositionLimit, model.upperPositionLimit
            objectives.append(StayFromJointLimits(lower, upper, **spec["joint_limits"]))
        if "singularity" in spec:
            objectives.append(SingularityRegularization(**spec["singularity"]))
        constraints = []
        for constraint in self.constraints:
            if isinstance(constraint, PhantomConstraint):
                if phantom is None:
                    raise ValueError(f"constraint {constraint.name!r} needs a phantom in the sim section")
                constraint = constraint.resolve(phantom)
            constraints.append(constraint)
        constraints.extend(extra)
        return ConstrainedController(
            model,
            tip_frame,
            objectives,
            constraints,
            dt=dt,
            solver=self.solver,
            solver_settings=self.solver_settings,
            limit_gain=self.limit_gain,
        )


OBJECTIVE_KEYS = {
    "tip_tracking": {"position_weight": 1.0, "orientation_weight": 0.1},
    "joint_motion": {"weight": 0.01},
    "keep_tool_direction": {"direction": None, "weight": 0.1},
    "joint_limits": {"gain": 0.01, "weight": 0.001},
    "singularity": {"threshold": 0.001, "max_weight": 0.05},
}


def parse_controller(data: object, file: str, key: str = "controller") -> ControllerConfig:
    """Validate a parsed `controller:` mapping; errors name the file and the key path."""
    reader = Reader(file)
    top = reader.mapping(
        data,
        key,
        (),
        ("solver", "solver_settings", "limit_gain", "objectives", "constraints"),
        none_is_empty=True,
    )
    solver = top.get("solver", "daqp")
    if solver not in qpsolvers.available_solvers:
        raise reader.fail(
            f"{key}.solver", solver, f"an installed solver: {', '.join(qpsolvers.available_solvers)}"
        )
    settings = top.get("solver_settings") or {}
    if not isinstance(settings, dict):
        raise reader.fail(f"{key}.solver_settings", settings, "a mapping of solver settings")
    limit_gain = reader.number(top.get("limit_gain", 1.0), f"{key}.limit_gain", positive=True)
    if limit_gain > 1.0:
        raise reader.fail(f"{key}.limit_gain", limit_gain, "a number in (0, 1]")
    objectives = _objectives(reader, top.get("objectives", {"tip_tracking": {}, "joint_motion": {}}), key)
    entries = reader.sequence(top.get("constraints", []), f"{key}.constraints", "constraints")
    constraints = tuple(
        _constraint(reader, entry, f"{key}.constraints[{i}]") for i, entry in enumerate(entries)
    )
    names = [c.name for c in constraints]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise reader.fail(f"{key}.constraints[{i}].name", name, "a name not used by another constraint")
    return ControllerConfig(solver, settings, limit_gain, objectives, constraints)


def _objectives(reader: Reader, data: object, key: str) -> dict[str, dict[str, Any]]:
    table = reader.mapping(data, f"{key}.objectives", (), tuple(OBJECTIVE_KEYS), none_is_empty=True)
    objectives: dict[str, dict[str, Any]] = {}
    for name, params in table.items():
        where = f"{key}.objectives.{name}"
        required = ("direction",) if name == "keep_tool_direction" else ()
        fields = reader.mapping(params, where, required, tuple(OBJECTIVE_KEYS[name]), none_is_empty=True)
        values: dict[str, Any] = {}
        for field in OBJECTIVE_KEYS[name]:
            if field == "direction":
                direction = reader.direction(fields["direction"], f"{where}.direction")
                values["direction"] = direction / np.linalg.norm(direction)
            elif field in fields:
                values[field] = reader.number(fields[field], f"{where}.{field}", minimum=0.0)
        objectives[name] = values
    return objectives


def _objectives_schema() -> js.Schema:
    """`controller.objectives`: each optional, its weights numbers >= 0."""
    objectives = {}
    for name, fields in OBJECTIVE_KEYS.items():
        properties = {
            field: js.direction("Normalised when read.")
            if field == "direction"
            else {**js.number(minimum=0.0), "default": default}
            for field, default in fields.items()
        }
        required = ("direction",) if name == "keep_tool_direction" else ()
        objectives[name] = js.mapping(properties, required, null=True)
    note = "Default: tip_tracking and joint_motion, with their default weights."
    return js.mapping(objectives, note=note, null=True)


def schema() -> js.Schema:
    """The JSON Schema of a `controller:` section (null: the defaults). Loose: `solver` is any
    name (the loader takes the solvers installed on the machine, which a schema shipped with
    the files cannot know), `solver_settings` any mapping (the solver's own), and constraint
    names used twice or normals fewer than the points are the loader's to refuse."""
    return js.mapping(
        {
            "solver": js.string("An installed qpsolvers solver: daqp (default), quadprog, osqp..."),
            "solver_settings": {"type": ["object", "null"], "description": "Passed to the solver."},
            "limit_gain": js.number(
                positive=True, maximum=1.0, note="Share of the distance to a joint limit one cycle may cover."
            ),
            "objectives": _objectives_schema(),
            "constraints": {"type": "array", "items": CONSTRAINTS.schema()},
        },
        null=True,
    )
