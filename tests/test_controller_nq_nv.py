"""The controller on models with nq != nv: a continuous joint (pinocchio's JointModelRUBZ,
q = (cos, sin), nq = 2, nv = 1) under two revolute joints, and the project's arm on a free-flyer
root (nq = 14, nv = 13). dq is nv-sized, pin.integrate keeps the configuration valid, the
revolute joints' position bounds hold, the continuous joint turns freely (teleop/controller/limits.py)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import qp_reference as reference

from sims.robots import ARM_HOME
from sims.urdf import iiwa_tool_urdf
from teleop.controller import (
    ConstrainedController,
    JointMotion,
    PoseTracking,
    PostureTarget,
    SingularityRegularization,
    SolveStatus,
    StayFromJointLimits,
    Targets,
    TipTracking,
)

SHOULDER_UPPER = 1.5  # rad
SPEEDS = np.array([2.0, 1.5, 1.5])  # rad/s: yaw, shoulder, elbow


def continuous_arm() -> tuple[pin.Model, int]:
    """A yaw continuous joint at the base, a shoulder and an elbow about y, links of 0.3, 0.25
    and 0.2 m up to the tip. The continuous joint has the URDF parser's +-1.01 on cos and sin."""
    model = pin.Model()
    up = [pin.SE3(np.eye(3), np.array([0, 0, length])) for length in (0.0, 0.3, 0.25, 0.2)]
    effort = np.array([10.0])
    yaw = model.addJoint(
        0, pin.JointModelRUBZ(), up[0], "yaw", effort, SPEEDS[:1], np.full(2, -1.01), np.full(2, 1.01)
    )
    shoulder = model.addJoint(
        yaw, pin.JointModelRY(), up[1], "shoulder", effort, SPEEDS[1:2], np.array([-1.0]), np.array([1.5])
    )
    elbow = model.addJoint(
        shoulder, pin.JointModelRY(), up[2], "elbow", effort, SPEEDS[2:], np.array([-2.0]), np.array([2.0])
    )
    tip = model.addFrame(pin.Frame("tip", elbow, up[3], pin.FrameType.OP_FRAME))
    return model, tip


MODEL, TIP = continuous_arm()


def configuration(yaw: float, shoulder: float, elbow: float) -> np.ndarray:
    return np.array([math.cos(yaw), math.sin(yaw), shoulder, elbow])


def tip_position(model: pin.Model, tip: int, q: np.ndarray) -> np.ndarray:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[tip].translation.copy()


def test_the_model_is_one_with_nq_different_from_nv() -> None:
    assert (MODEL.nq, MODEL.nv) == (4, 3)


def test_joint_bounds_are_nv_sized_and_absent_for_the_continuous_joints_position() -> None:
    controller = ConstrainedController(MODEL, TIP, [TipTracking()], dt=1e-3, limit_gain=0.5)
    # Shoulder 1e-4 rad below its upper limit: 0.5 * 1e-4 / 1e-3 = 0.05 rad/s. The elbow is
    # 1.2 rad from its limits, and cos(3) = -0.99 is within the yaw's +-1.01: velocity limits.
    q = configuration(3.0, SHOULDER_UPPER - 1e-4, 0.8)
    lower, upper = controller.joint_bounds(q)
    np.testing.assert_allclose(upper, [2.0, 0.05, 1.5], rtol=1e-9)
    np.testing.assert_array_equal(lower, -SPEEDS)
    # The cycle's QP carries the same bounds, and so does its shortcut far from every limit.
    for at in (q, configuration(-2.0, 0.6, 0.8)):
        controller.step(at, Targets())
        problem, (low, high) = controller.problem(), controller.joint_bounds(at)
        np.testing.assert_allclose(problem.lb[:3], low, rtol=1e-12)
        np.testing.assert_allclose(problem.ub[:3], high, rtol=1e-12)


def test_a_step_moves_the_tip_as_commanded_and_integrates_to_a_unit_complex() -> None:
    controller = ConstrainedController(MODEL, TIP, [TipTracking(1.0, 0.0), JointMotion(1e-4)])
    q = configuration(2.0, 0.6, 0.8)
    target = np.r_[1e-5, -2e-5, 5e-6, 0.0, 0.0, 0.0]  # m over the cycle, within the joints' speeds
    solution = controller.step(q, Targets(tip=target))
    assert solution.status is SolveStatus.OPTIMAL and solution.dq.shape == (3,)
    predicted = controller.state.jacobian[:3] @ solution.dq
    np.testing.assert_allclose(predicted, target[:3], atol=1e-9)
    moved = pin.integrate(MODEL, q, solution.dq)
    assert abs(math.hypot(moved[0], moved[1]) - 1.0) < 1e-15
    # The tip really moves by J dq, up to second order in dq (|dq| ~ 1e-4 rad, links < 0.5 m).
    actual = tip_position(MODEL, TIP, moved) - tip_position(MODEL, TIP, q)
    assert np.linalg.norm(actual - predicted) < 1e-7 < np.linalg.norm(target)


def test_the_continuous_joint_turns_past_pi_while_the_shoulder_stays_within_its_limit() -> None:
    controller = ConstrainedController(MODEL, TIP, [TipTracking(1.0, 0.0), JointMotion(1e-3)], limit_gain=0.5)
    q, yaw, turn = configuration(3.0, 1.4, 0.8), 3.0, 1.5e-3  # rad per cycle about z
    rotation = pin.utils.rotate("z", turn)
    shoulder = []
    for _ in range(500):
        tip = tip_position(MODEL, TIP, q)
        outward = np.r_[tip[:2], 0.0] / np.linalg.norm(tip[:2])
        target = np.r_[rotation @ tip - tip + 1e-4 * outward, 0.0, 0.0, 0.0]  # past the reach
        solution = controller.step(q, Targets(tip=target))
        assert solution.status is SolveStatus.OPTIMAL
        q, yaw = pin.integrate(MODEL, q, solution.dq), yaw + solution.dq[0]
        shoulder.append(q[2])
    assert max(shoulder) <= SHOULDER_UPPER + 1e-12
    assert max(shoulder) > SHOULDER_UPPER - 1e-4  # the bound was what stopped it
    assert yaw > math.pi + 0.5  # past +-pi, where the old coordinate-wise rule had a limit
    assert abs(math.hypot(q[0], q[1]) - 1.0) < 1e-12
    assert math.atan2(q[1], q[0]) == pytest.approx(yaw - 2 * math.pi, abs=1e-9)


def test_joint_space_objectives_are_nv_sized_with_tangent_errors() -> None:
    controller = ConstrainedController(MODEL, TIP, [TipTracking()])
    state = controller.state
    state.update(configuration(3.0, 0.6, 0.8))
    targets, limits = Targets(), (MODEL.lowerPositionLimit, MODEL.upperPositionLimit)
    stay = StayFromJointLimits(*limits, gain=0.5).term(state, targets)
    # Mid-range: shoulder (-1 + 1.5) / 2 = 0.25, elbow 0; the continuous joint has none.
    np.testing.assert_allclose(stay.target, [0.0, 0.5 * (0.25 - 0.6), 0.5 * (0.0 - 0.8)], rtol=1e-15)
    # From yaw 3 to -3 the short way is +(2 pi - 6), not -6.
    posture = PostureTarget(configuration(-3.0, 0.5, 0.1)).term(state, targets)
    np.testing.assert_allclose(posture.target, [2 * math.pi - 6.0, -0.1, -0.7], rtol=1e-12)
    others = [objective.term(state, targets) for objective in (JointMotion(), SingularityRegularization())]
    for term in (stay, posture, *others):
        assert term.matrix.shape == (3, 3) and term.target.shape == term.weights.shape == (3,)


def test_the_assembler_solves_the_reference_problem_on_the_continuous_arm() -> None:
    objectives = [
        TipTracking(1.0, 0.0),
        JointMotion(1e-3),
        StayFromJointLimits(MODEL.lowerPositionLimit, MODEL.upperPositionLimit, 0.5, 0.1),
        PostureTarget(configuration(-3.0, 0.5, 0.1), 1e-2),
        SingularityRegularization(threshold=0.5, max_weight=0.05),
    ]
    controller = ConstrainedController(MODEL, TIP, objectives, limit_gain=0.5)
    q = configuration(3.0, SHOULDER_UPPER - 2e-3, 0.8)
    for tick in range(100):
        targets = Targets(tip=np.r_[2e-5 * math.cos(tick / 10), 2e-5, 1e-5, 0.0, 0.0, 0.0])
        expected = reference.step(controller, q, targets)
        found = controller.step(q, targets)
        np.testing.assert_allclose(found.dq, expected.dq, rtol=0, atol=1e-12)
        q = pin.integrate(MODEL, q, found.dq)


def test_pose_and_posture_objectives_solve_pinks_problem_on_the_continuous_arm() -> None:
    pink = pytest.importorskip("pink")
    from pink.limits import VelocityLimit
    from pink.tasks import FrameTask, PostureTask

    q, posture_target = configuration(3.0, 0.6, 0.8), configuration(-3.0, 0.5, 0.1)
    data = MODEL.createData()
    pin.framesForwardKinematics(MODEL, data, q)
    target = data.oMf[TIP].copy()
    target.translation = target.translation + np.array([0.004, -0.002, 0.003])
    frame_task = FrameTask("tip", position_cost=1.0, orientation_cost=0.0)
    frame_task.set_target(target)
    posture = PostureTask(cost=1e-2)
    posture.set_target(posture_target)
    # Far from the revolute limits our bounds are the velocity limits: Pink's VelocityLimit.
    limits = [VelocityLimit(MODEL)]
    configuration_ = pink.Configuration(MODEL, data, q)
    expected = pink.solve_ik(configuration_, [frame_task, posture], 1e-3, solver="daqp", limits=limits)
    objectives = [PoseTracking(target, 1.0, 0.0), PostureTarget(posture_target, 1e-2)]
    found = ConstrainedController(MODEL, TIP, objectives, dt=1e-3, limit_gain=0.5).step(q, Targets())
    np.testing.assert_allclose(found.q_dot, expected, atol=1e-6)
    assert abs(found.q_dot[0]) > 1e-3  # the posture term moved the yaw (the short way)


def test_an_arm_on_a_free_flyer_steps_with_a_unit_quaternion_and_its_arms_bounds() -> None:
    model = pin.buildModelFromXML(iiwa_tool_urdf(), pin.JointModelFreeFlyer())
    fixed = pin.buildModelFromXML(iiwa_tool_urdf())
    tip, fixed_tip = model.getFrameId("tool_tip"), fixed.getFrameId("tool_tip")
    q = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, math.sin(0.2), math.cos(0.2), ARM_HOME]  # yawed 0.4 rad
    objectives = [TipTracking(1.0, 0.1), JointMotion(0.01)]
    controller = ConstrainedController(model, tip, objectives)
    lower, upper = controller.joint_bounds(q)
    arm_lower, arm_upper = ConstrainedController(fixed, fixed_tip, objectives).joint_bounds(ARM_HOME)
    np.testing.assert_array_equal(lower[6:], arm_lower)
    np.testing.assert_array_equal(upper[6:], arm_upper)
    np.testing.assert_array_equal(upper[:6], model.velocityLimit[:6])  # no position bound on the base
    target = np.r_[1e-5, -2e-5, 1e-5, 0.0, 0.0, 0.0]
    solution = controller.step(q, Targets(tip=target))
    assert solution.status is SolveStatus.OPTIMAL and solution.dq.shape == (13,)
    predicted = controller.state.jacobian @ solution.dq
    np.testing.assert_allclose(predicted, target, atol=1e-7)
    moved = pin.integrate(model, q, solution.dq)
    assert abs(np.linalg.norm(moved[3:7]) - 1.0) < 1e-15
    actual = tip_position(model, tip, moved) - tip_position(model, tip, q)
    np.testing.assert_allclose(actual, predicted[:3], atol=1e-9)
