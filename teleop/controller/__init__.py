"""The constrained slave controller and its virtual-fixture constraint library."""

from teleop.controller.compiled import CompiledCycle
from teleop.controller.constraints import (
    BoundaryPlanes,
    Constraint,
    MoveAlongCurve,
    MoveAlongLine,
    RemoteCenterOfMotion,
    RotateAboutLine,
    Rows,
    SlaveCollision,
    Softness,
    StayOnPlane,
    StayOnPoint,
    StayWithinSphere,
    TipDirection,
    polyhedron_directions,
)
from teleop.controller.controller import ConstrainedController, ControlProblem, ControlSolution, SolveStatus
from teleop.controller.objectives import (
    JointMotion,
    KeepToolDirection,
    PoseTracking,
    PostureTarget,
    SingularityRegularization,
    StayFromJointLimits,
    Term,
    TipTracking,
)
from teleop.controller.state import CycleState

__all__ = [
    "BoundaryPlanes",
    "CompiledCycle",
    "ConstrainedController",
    "Constraint",
    "ControlProblem",
    "ControlSolution",
    "CycleState",
    "JointMotion",
    "KeepToolDirection",
    "MoveAlongCurve",
    "MoveAlongLine",
    "PoseTracking",
    "PostureTarget",
    "RemoteCenterOfMotion",
    "RotateAboutLine",
    "Rows",
    "SingularityRegularization",
    "SlaveCollision",
    "Softness",
    "SolveStatus",
    "StayFromJointLimits",
    "StayOnPlane",
    "StayOnPoint",
    "StayWithinSphere",
    "Term",
    "TipDirection",
    "TipTracking",
    "polyhedron_directions",
]
