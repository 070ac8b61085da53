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


class ControllerConfigError(ValueError):
    def __init__(self, file: str, key: str, value: object, expected: str) -> None:
        self.file, self.key, self.value, self.expected = file, key, value, expected
        super().__init__(f"{file}: {key}: got {value!r}, expected {expected}")


class _Reader:
    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, key: str, value: object, expected: str) -> ControllerConfigError:
        return ControllerConfigError(self.file, key, value, expected)

    def table(
        self, value: object, key: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
    ) -> dict:
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise self.fail(key, value, "a mapping")
        for name in value:
            if name not in allowed:
                raise self.fail(f"{key}.{name}", name, f"one of the keys: {', '.join(allowed)}")
        for name in required:
            if name not in value:
                raise self.fail(f"{key}.{name}", None, "a value (this key is required)")
        return value

    def number(
        self,
        table: dict,
        name: str,
        key: str,
        default: float,
        *,
        positive: bool = False,
        minimum: float | None = None,
    ) -> float:
        value = table.get(name, default)
        where = f"{key}.{name}"
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.fail(where, value, "a finite number")
        if positive and value <= 0:
            raise self.fail(where, value, "a number > 0")
        if minimum is not None and value < minimum:
            raise self.fail(where, value, f"a number >= {minimum:g}")
        return float(value)

    def vectors(self, table: dict, name: str, key: str, count: int | None = None) -> np.ndarray:
        value = table.get(name)
        where = f"{key}.{name}"
        ok = (
            isinstance(value, list)
            and value
            and all(
                isinstance(row, list)
                and len(row) == 3
                and all(isinstance(v, int | float) and not isinstance(v, bool) for v in row)
                for row in value
            )
        )
        if not ok or (count is not None and len(value) != count):
            expected = "a list of [x, y, z] points" if count is None else f"{count} [x, y, z] rows"
            raise self.fail(where, value, expected)
        return np.array(value, dtype=float)

    def vector(self, table: dict, name: str, key: str, *, direction: bool = False) -> np.ndarray:
        value = table.get(name)
        if (
            not isinstance(value, list)
            or len(value) != 3
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            raise self.fail(f"{key}.{name}", value, "a list of 3 numbers")
        vector = np.array(value, dtype=float)
        if direction and np.linalg.norm(vector) < 1e-12:
            raise self.fail(f"{key}.{name}", value, "a non-zero direction")
        return vector


_COMMON = ("kind", "name", "soft")
CONSTRAINT_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "boundary_planes": (("points", "normals"), ("margin", "shaft_points")),
    "sphere": (("center", "radius"), ("latitudes", "longitudes")),
    "point": (("point",), ("tolerance",)),
    "line": (("point", "direction"), ("tolerance",)),
    "curve": (("points",), ("tolerance",)),
    "plane": (("point", "normal"), ("tolerance",)),
    "rotation_axis": (("axis",), ("tolerance",)),
    "rcm": (("port", "tolerance", "shaft_length"), ()),
    # Geometry from the session's phantom (resolved when the session builds the controller):
    "phantom_wire": ((), ("tolerance", "offset")),
    "phantom_boundary": (("shaft_length",), ("threshold", "margin", "max_rows")),
}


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
        from teleop.controller.anatomy import MeshBoundary

        return MeshBoundary(
            self.name, geometry["vertices"], geometry["triangles"], soft=self.soft, **self.params
        )


def _constraint(reader: _Reader, entry: object, key: str) -> Constraint:
    if not isinstance(entry, dict) or entry.get("kind") not in CONSTRAINT_KEYS:
        kind = entry.get("kind") if isinstance(entry, dict) else entry
        raise reader.fail(f"{key}.kind", kind, f"one of {', '.join(CONSTRAINT_KEYS)}")
    kind = entry["kind"]
    required, optional = CONSTRAINT_KEYS[kind]
    table = reader.table(entry, key, (*_COMMON, *required, *optional), ("name", *required))
    name = table["name"]
    if not isinstance(name, str) or not name:
        raise reader.fail(f"{key}.name", name, "a non-empty string")
    soft = None
    if table.get("soft") is not None:
        soft_table = reader.table(table["soft"], f"{key}.soft", ("cost", "slack_limit"), ("cost",))
        soft = Softness(
            reader.number(soft_table, "cost", f"{key}.soft", 1.0, positive=True),
            reader.number(soft_table, "slack_limit", f"{key}.soft", math.inf, positive=True)
            if "slack_limit" in soft_table
            else math.inf,
        )
    tolerance = reader.number(table, "tolerance", key, 1e-6, minimum=0.0)
    if kind == "phantom_wire":
        return PhantomConstraint(
            kind, name, {"tolerance": tolerance, "offset": reader.number(table, "offset", key, 0.003)}, soft
        )
    if kind == "phantom_boundary":
        rows = table.get("max_rows", 32)
        if isinstance(rows, bool) or not isinstance(rows, int) or rows < 1:
            raise reader.fail(f"{key}.max_rows", rows, "an integer >= 1")
        params = {
            "shaft_length": reader.number(table, "shaft_length", key, 0.0, positive=True),
            "threshold": reader.number(table, "threshold", key, 0.002, positive=True),
            "margin": reader.number(table, "margin", key, 0.0005, minimum=0.0),
            "max_rows": rows,
        }
        return PhantomConstraint(kind, name, params, soft)
    if kind == "boundary_planes":
        points = reader.vectors(table, "points", key)
        normals = reader.vectors(table, "normals", key, len(points))
        if np.any(np.linalg.norm(normals, axis=1) < 1e-12):
            raise reader.fail(f"{key}.normals", table["normals"], "non-zero directions")
        shaft = table.get("shaft_points", [0.0])
        if (
            not isinstance(shaft, list)
            or not shaft
            or not all(isinstance(v, int | float) and v >= 0 for v in shaft)
        ):
            raise reader.fail(f"{key}.shaft_points", shaft, "a list of distances >= 0 behind the tip (m)")
        normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
        return BoundaryPlanes(
            name, points, normals, reader.number(table, "margin", key, 0.0), tuple(map(float, shaft)), soft
        )
    if kind == "sphere":
        resolution = []
        for field in ("latitudes", "longitudes"):
            value = table.get(field, 4)
            if isinstance(value, bool) or not isinstance(value, int) or value < 2:
                raise reader.fail(f"{key}.{field}", value, "an integer >= 2")
            resolution.append(value)
        radius = reader.number(table, "radius", key, 0.0, positive=True)
        return StayWithinSphere(name, reader.vector(table, "center", key), radius, *resolution, soft)
    if kind == "point":
        return StayOnPoint(name, reader.vector(table, "point", key), tolerance, soft)
    if kind == "line":
        return MoveAlongLine(
            name,
            reader.vector(table, "point", key),
            reader.vector(table, "direction", key, direction=True),
            tolerance,
            soft,
        )
    if kind == "curve":
        points = reader.vectors(table, "points", key)
        if len(points) < 2:
            raise reader.fail(f"{key}.points", table["points"], "at least 2 points")
        return MoveAlongCurve(name, points, tolerance, soft)
    if kind == "plane":
        return StayOnPlane(
            name,
            reader.vector(table, "point", key),
            reader.vector(table, "normal", key, direction=True),
            tolerance,
            soft,
        )
    if kind == "rotation_axis":
        return RotateAboutLine(name, reader.vector(table, "axis", key, direction=True), tolerance, soft)
    return RemoteCenterOfMotion(
        name,
        reader.vector(table, "port", key),
        reader.number(table, "tolerance", key, 0.0, positive=True),
        reader.number(table, "shaft_length", key, 0.0, positive=True),
        soft,
    )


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
        self, model: pin.Model, tip_frame: int, dt: float, phantom: dict[str, np.ndarray] | None = None
    ) -> tuple[ConstrainedController, list, list[Constraint]]:
        controller = ConstrainedController(
            model, tip_frame, dt, self.solver, self.solver_settings, self.limit_gain
        )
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
        return controller, objectives, constraints


OBJECTIVE_KEYS = {
    "tip_tracking": {"position_weight": 1.0, "orientation_weight": 0.1},
    "joint_motion": {"weight": 0.01},
    "keep_tool_direction": {"direction": None, "weight": 0.1},
    "joint_limits": {"gain": 0.01, "weight": 0.001},
    "singularity": {"threshold": 0.001, "max_weight": 0.05},
}


def parse_controller(data: object, file: str, key: str = "controller") -> ControllerConfig:
    """Validate a parsed `controller:` mapping; errors name the file and the key path."""
    reader = _Reader(file)
    top = reader.table(data, key, ("solver", "solver_settings", "limit_gain", "objectives", "constraints"))
    solver = top.get("solver", "daqp")
    if solver not in qpsolvers.available_solvers:
        raise reader.fail(
            f"{key}.solver", solver, f"an installed solver: {', '.join(qpsolvers.available_solvers)}"
        )
    settings = top.get("solver_settings") or {}
    if not isinstance(settings, dict):
        raise reader.fail(f"{key}.solver_settings", settings, "a mapping of solver settings")
    limit_gain = reader.number(top, "limit_gain", key, 1.0, positive=True)
    if limit_gain > 1.0:
        raise reader.fail(f"{key}.limit_gain", limit_gain, "a number in (0, 1]")
    default_objectives = {"tip_tracking": {}, "joint_motion": {}}
    objectives_table = reader.table(
        top.get("objectives", default_objectives), f"{key}.objectives", tuple(OBJECTIVE_KEYS)
    )
    objectives: dict[str, dict[str, Any]] = {}
    for name, params in objectives_table.items():
        where = f"{key}.objectives.{name}"
        table = reader.table(
            params,
            where,
            tuple(OBJECTIVE_KEYS[name]),
            ("direction",) if name == "keep_tool_direction" else (),
        )
        values: dict[str, Any] = {}
        for field, default in OBJECTIVE_KEYS[name].items():
            if field == "direction":
                direction = reader.vector(table, "direction", where, direction=True)
                values["direction"] = direction / np.linalg.norm(direction)
            elif field in table:
                values[field] = reader.number(table, field, where, default, minimum=0.0)
        objectives[name] = values
    entries = top.get("constraints", [])
    if not isinstance(entries, list):
        raise reader.fail(f"{key}.constraints", entries, "a list of constraints")
    constraints = tuple(
        _constraint(reader, entry, f"{key}.constraints[{i}]") for i, entry in enumerate(entries)
    )
    names = [c.name for c in constraints]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise reader.fail(f"{key}.constraints[{i}].name", name, "a name not used by another constraint")
    return ControllerConfig(solver, settings, limit_gain, objectives, constraints)
