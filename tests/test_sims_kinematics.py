"""PyBullet and pinocchio agree on the tool tip for both robots (same generated URDF)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from sims.robots import make_arm, make_steady_hand
from sims.urdf import iiwa_tool_urdf, steady_hand_urdf
from sims.world import World

ROBOTS = {"arm": make_arm, "steady_hand": make_steady_hand}
ASSETS = Path(__file__).resolve().parents[1] / "sims" / "assets"


@pytest.fixture(params=list(ROBOTS), scope="module")
def robot(request):
    world = World()
    yield ROBOTS[request.param](world)
    world.close()


def pybullet_tip(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    robot.reset(q)
    return robot.measured_cp()


def test_tip_pose_agrees_over_1000_random_configurations(robot) -> None:
    kinematics = robot.kinematics()
    model, data = kinematics.model, kinematics.model.createData()
    rng = np.random.default_rng(0)
    worst_position = worst_angle = 0.0
    for _ in range(1000):
        q = rng.uniform(robot.lower, robot.upper)
        position, rotation = pybullet_tip(robot, q)
        pin.framesForwardKinematics(model, data, q)
        placement = data.oMf[kinematics.tip_frame]
        worst_position = max(worst_position, float(np.max(np.abs(placement.translation - position))))
        worst_angle = max(worst_angle, float(np.linalg.norm(pin.log3(placement.rotation.T @ rotation))))
    assert worst_position < 1e-9
    assert worst_angle < 1e-9


def test_jacobian_matches_finite_differences_of_pybullet(robot) -> None:
    kinematics = robot.kinematics()
    model, data = kinematics.model, kinematics.model.createData()
    rng = np.random.default_rng(1)
    step = 1e-6
    for _ in range(10):
        q = rng.uniform(robot.lower * 0.9, robot.upper * 0.9)
        jacobian = pin.computeFrameJacobian(model, data, q, kinematics.tip_frame, pin.LOCAL_WORLD_ALIGNED)
        numeric = np.empty_like(jacobian)
        for i in range(robot.dof):
            offset = np.zeros(robot.dof)
            offset[i] = step
            p_plus, r_plus = pybullet_tip(robot, q + offset)
            p_minus, r_minus = pybullet_tip(robot, q - offset)
            numeric[:3, i] = (p_plus - p_minus) / (2 * step)
            numeric[3:, i] = pin.log3(r_plus @ r_minus.T) / (2 * step)
        np.testing.assert_allclose(jacobian, numeric, atol=1e-7)


def test_limits_come_from_the_urdf(robot) -> None:
    model = robot.kinematics().model
    np.testing.assert_array_equal(model.lowerPositionLimit, robot.lower)
    np.testing.assert_array_equal(model.upperPositionLimit, robot.upper)
    np.testing.assert_array_equal(model.velocityLimit, robot.velocity_limit)
    assert np.all(robot.velocity_limit > 0)


def test_shipped_urdfs_are_the_generated_defaults() -> None:
    assert (ASSETS / "iiwa_tool.urdf").read_text() == iiwa_tool_urdf()
    assert (ASSETS / "steady_hand.urdf").read_text() == steady_hand_urdf()


def test_commands_outside_the_limits_are_refused() -> None:
    from sims.errors import SimError

    with World() as world:
        robot = make_steady_hand(world)
        with pytest.raises(SimError, match="outside the limits"):
            robot.servo_jp(np.array([0.2, 0, 0, 0, 0]))
        with pytest.raises(SimError, match="5 finite values"):
            robot.servo_jp(np.zeros(4))
