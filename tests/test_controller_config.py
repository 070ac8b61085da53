"""The `controller:` session section: builds the declared controller; errors name the key."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from sims.urdf import steady_hand_urdf
from teleop.controller import BoundaryPlanes, JointMotion, SolveStatus, StayWithinSphere, Targets, TipTracking
from teleop.controller.config import ControllerConfigError, parse_controller

MODEL = pin.buildModelFromXML(steady_hand_urdf())


def test_declared_controller_is_built_and_enforces_its_constraints() -> None:
    config = parse_controller(
        {
            "solver": "daqp",
            "objectives": {"tip_tracking": {"position_weight": 2.0}, "joint_motion": {"weight": 0.02}},
            "constraints": [
                {
                    "kind": "boundary_planes",
                    "name": "floor",
                    "points": [[0, 0, 0.13997]],
                    "normals": [[0, 0, 1]],
                },
                {
                    "kind": "sphere",
                    "name": "ball",
                    "center": [0, 0, 0.14],
                    "radius": 0.003,
                    "soft": {"cost": 10.0},
                },
            ],
        },
        "session.yaml",
    )
    controller = config.build(MODEL, MODEL.getFrameId("tool_tip"), 0.001)
    objectives, constraints = controller.objectives, controller.constraints
    assert isinstance(objectives[0], TipTracking) and objectives[0].position_weight == 2.0
    assert isinstance(objectives[1], JointMotion) and objectives[1].weight == 0.02
    assert isinstance(constraints[0], BoundaryPlanes) and isinstance(constraints[1], StayWithinSphere)
    assert constraints[1].soft.cost == 10.0
    solution = controller.step(np.zeros(MODEL.nq), Targets(tip=np.r_[0, 0, -1e-3, 0, 0, 0]))
    assert solution.status is SolveStatus.OPTIMAL
    assert controller.state.jacobian[2] @ solution.dq == pytest.approx(-3e-5, abs=1e-9)


def test_defaults() -> None:
    config = parse_controller({}, "s.yaml")
    assert config.solver == "daqp" and set(config.objectives) == {"tip_tracking", "joint_motion"}


@pytest.mark.parametrize(
    ("section", "key"),
    [
        ({"solver": "gurobi"}, "controller.solver"),
        ({"limit_gain": 2.0}, "controller.limit_gain"),
        ({"objectives": {"tip_trackin": {}}}, "controller.objectives.tip_trackin"),
        ({"objectives": {"joint_motion": {"weight": -1.0}}}, "controller.objectives.joint_motion.weight"),
        ({"objectives": {"keep_tool_direction": {}}}, "controller.objectives.keep_tool_direction.direction"),
        ({"constraints": [{"kind": "wall", "name": "a"}]}, "controller.constraints[0].kind"),
        (
            {"constraints": [{"kind": "sphere", "name": "a", "center": [0, 0, 0]}]},
            "controller.constraints[0].radius",
        ),
        (
            {"constraints": [{"kind": "sphere", "name": "a", "center": [0, 0], "radius": 0.01}]},
            "controller.constraints[0].center",
        ),
        (
            {"constraints": [{"kind": "line", "name": "a", "point": [0, 0, 0], "direction": [0, 0, 0]}]},
            "controller.constraints[0].direction",
        ),
        (
            {
                "constraints": [
                    {
                        "kind": "boundary_planes",
                        "name": "a",
                        "points": [[0, 0, 0]],
                        "normals": [[0, 0, 1], [0, 1, 0]],
                    }
                ]
            },
            "controller.constraints[0].normals",
        ),
        (
            {
                "constraints": [
                    {"kind": "rcm", "name": "a", "port": [0, 0, 0], "tolerance": 0.0, "shaft_length": 0.03}
                ]
            },
            "controller.constraints[0].tolerance",
        ),
        (
            {
                "constraints": [
                    {"kind": "point", "name": "a", "point": [0, 0, 0], "soft": {"slack_limit": 1.0}}
                ]
            },
            "controller.constraints[0].soft.cost",
        ),
        (
            {
                "constraints": [
                    {"kind": "point", "name": "a", "point": [0, 0, 0]},
                    {"kind": "point", "name": "a", "point": [0, 0, 0]},
                ]
            },
            "controller.constraints[1].name",
        ),
        ({"constraints": [{"kind": "point", "point": [0, 0, 0]}]}, "controller.constraints[0].name"),
    ],
)
def test_errors_name_the_key(section: dict, key: str) -> None:
    with pytest.raises(ControllerConfigError) as raised:
        parse_controller(section, "session.yaml")
    assert raised.value.key == key, str(raised.value)
    assert str(raised.value).startswith(f"session.yaml: {key}: got")
