"""The compiled cycle solves the same QP as the inspectable build()."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from sims.phantoms import sinus_cavity
from sims.robots import ARM_HOME
from sims.urdf import iiwa_tool_urdf
from teleop.controller import (
    BoundaryPlanes,
    CompiledCycle,
    ConstrainedController,
    JointMotion,
    RemoteCenterOfMotion,
    SlaveCollision,
    Softness,
    StayWithinSphere,
    TipTracking,
)
from teleop.controller.anatomy import MeshBoundary

MODEL = pin.buildModelFromXML(iiwa_tool_urdf())
TIP = MODEL.getFrameId("tool_tip")


def test_compiled_equals_general_along_a_motion() -> None:
    general = ConstrainedController(MODEL, TIP)
    general.state.update(ARM_HOME)
    tip, axis = general.state.tip_position.copy(), general.state.tool_axis.copy()
    cavity = sinus_cavity(seed=0, subdivisions=4)
    vertices = cavity.vertices + (tip - cavity.vertices[np.argmin(cavity.vertices[:, 2])] - [0, 0, 0.001])
    constraints = [
        BoundaryPlanes(
            "floor", np.array([tip - [0, 0, 5e-4]]), np.array([[0.0, 0, 1]]), soft=Softness(10.0, 1e-4)
        ),
        StayWithinSphere("ball", tip, 0.003),
        RemoteCenterOfMotion("rcm", tip - 0.015 * axis, 0.0005, 0.03),
        SlaveCollision("other", tip + np.array([[0.004, 0, 0], [0, 0.004, 0]]), np.zeros((2, 3)), 0.002),
        MeshBoundary("sinus", vertices, cavity.triangles, 0.03, max_rows=8),
    ]
    objectives = [TipTracking(1.0, 0.1), JointMotion(0.01)]
    compiled = CompiledCycle(ConstrainedController(MODEL, TIP), objectives, constraints)
    q = ARM_HOME.copy()
    for tick in range(300):
        desired = np.r_[2e-5 * np.array([np.cos(tick / 30), np.sin(tick / 30), -1.0]), 0, 0, 0]
        expected = general.step(q, objectives, {"tip": desired}, constraints)
        found = compiled.step(q, {"tip": desired})
        np.testing.assert_allclose(found.dq, expected.dq, rtol=0, atol=1e-12)
        assert found.active == expected.active
        assert found.slack.keys() == expected.slack.keys()
        q = q + expected.dq


def test_pose_and_posture_objectives_solve_pinks_problem() -> None:
    """Runs where the bench extra (pin-pink) is installed; the benchmark checks it too."""
    pink = pytest.importorskip("pink")
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask, PostureTask

    from teleop.controller import PoseTracking, PostureTarget

    data = MODEL.createData()
    pin.framesForwardKinematics(MODEL, data, ARM_HOME)
    target = data.oMf[TIP].copy()
    target.translation = target.translation + np.array([0.004, -0.002, 0.003])
    frame_task = FrameTask("tool_tip", position_cost=1.0, orientation_cost=0.5)
    frame_task.set_target(target)
    posture = PostureTask(cost=1e-3)
    posture.set_target(ARM_HOME)
    limits = [ConfigurationLimit(MODEL, config_limit_gain=0.5), VelocityLimit(MODEL)]
    expected = pink.solve_ik(
        pink.Configuration(MODEL, data, ARM_HOME), [frame_task, posture], 1e-3, solver="daqp", limits=limits
    )
    ours = ConstrainedController(MODEL, TIP, dt=1e-3, limit_gain=0.5)
    cycle = CompiledCycle(ours, [PoseTracking(target, 1.0, 0.5), PostureTarget(ARM_HOME, 1e-3)], [])
    np.testing.assert_allclose(cycle.step(ARM_HOME, {}).q_dot, expected, atol=1e-6)
