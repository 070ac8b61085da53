"""Constraints by kind: `base` (the row form every constraint writes), `fixed` (fixtures fixed in
the world), `tool` (shaft points, the remote centre of motion, other slaves), `anatomy` (the
shaft against a triangle mesh)."""

from teleop.controller.constraints.anatomy import MeshBoundary
from teleop.controller.constraints.base import Constraint, FixedForm, FixedRows, Rows, Softness
from teleop.controller.constraints.fixed import (
    BoundaryPlanes,
    MoveAlongCurve,
    MoveAlongLine,
    RotateAboutLine,
    StayOnPlane,
    StayOnPoint,
    StayWithinSphere,
    TipDirection,
    polyhedron_directions,
)
from teleop.controller.constraints.tool import RemoteCenterOfMotion, SlaveCollision, shaft_coefficients

__all__ = [
    "BoundaryPlanes",
    "Constraint",
    "FixedForm",
    "FixedRows",
    "MeshBoundary",
    "MoveAlongCurve",
    "MoveAlongLine",
    "RemoteCenterOfMotion",
    "RotateAboutLine",
    "Rows",
    "SlaveCollision",
    "Softness",
    "StayOnPlane",
    "StayOnPoint",
    "StayWithinSphere",
    "TipDirection",
    "polyhedron_directions",
    "shaft_coefficients",
]
