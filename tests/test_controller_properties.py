"""Controller invariants over long motions: limits never crossed, hard fixtures hold, RCM kept,
anatomy boundaries respected."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import qp_reference as reference
from hypothesis import given, settings
from hypothesis import strategies as st

from sims.phantoms import sinus_cavity
from sims.robots import ARM_HOME, STEADY_HAND_HOME
from sims.urdf import iiwa_tool_urdf, steady_hand_urdf
from teleop.controller import (
    BoundaryPlanes,
    ConstrainedController,
    JointMotion,
    MeshBoundary,
    RemoteCenterOfMotion,
    SolveStatus,
    Targets,
    TipTracking,
)

MODELS = {
    "arm": (pin.buildModelFromXML(iiwa_tool_urdf()), ARM_HOME),
    "steady_hand": (pin.buildModelFromXML(steady_hand_urdf()), STEADY_HAND_HOME),
}
OBJECTIVES = [TipTracking(1.0, 0.1), JointMotion(0.01)]


def tip_position(model, data, frame, q):
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[frame].translation.copy(), data.oMf[frame].rotation.copy()


@settings(max_examples=20, deadline=None)
@given(
    robot=st.sampled_from(list(MODELS)),
    seed=st.integers(0, 2**32 - 1),
    speed=st.floats(0.001, 0.5),  # m/s of commanded tip motion: from gentle to far over the limits
)
def test_random_motion_never_crosses_limits_and_keeps_the_floor(robot, seed, speed) -> None:
    model, home = MODELS[robot]
    data, frame = model.createData(), model.getFrameId("tool_tip")
    start_tip, _ = tip_position(model, data, frame, home)
    floor = BoundaryPlanes(
        "floor", np.array([start_tip - [0, 0, 0.002]]), np.array([[0.0, 0, 1]]), shaft_points=(0.0,)
    )
    ctl = ConstrainedController(model, frame, OBJECTIVES, [floor])
    rng = np.random.default_rng(seed)
    q = home.copy()
    direction = rng.normal(size=6)
    for _ in range(300):
        direction = 0.9 * direction + 0.1 * rng.normal(size=6)  # a wandering command
        desired = np.r_[
            speed * 1e-3 * direction[:3] / np.linalg.norm(direction[:3]), 0.02 * 1e-3 * direction[3:]
        ]
        # The reference's joint bounds are clipped arrays; the assembler's have their own code
        # near the limits and far from them: both must give the same steps.
        expected = reference.step(ctl, q, Targets(tip=desired))
        solution = ctl.step(q, Targets(tip=desired))
        assert solution.status is SolveStatus.OPTIMAL
        np.testing.assert_allclose(solution.dq, expected.dq, rtol=0, atol=1e-12)
        assert np.all(np.abs(solution.q_dot) <= model.velocityLimit + 1e-9)
        q = q + solution.dq
        assert np.all(q >= model.lowerPositionLimit - 1e-12) and np.all(q <= model.upperPositionLimit + 1e-12)
        tip, _ = tip_position(model, data, frame, q)
        # The row is linearized: the true plane holds up to the second-order term, at 0.5 mm per
        # cycle about reach x dq^2 = 0.6 m x (1e-3 rad)^2 < 1 um, and it does not accumulate.
        assert tip[2] >= start_tip[2] - 0.002 - 2e-6


def test_remote_center_of_motion_over_a_long_random_tip_motion() -> None:
    model, home = MODELS["arm"]
    data, frame = model.createData(), model.getFrameId("tool_tip")
    tip, rotation = tip_position(model, data, frame, home)
    port = tip - 0.015 * rotation[:, 2]
    tolerance = 2e-4
    rcm = RemoteCenterOfMotion("trocar", port, tolerance, shaft_length=0.03)
    ctl = ConstrainedController(model, frame, OBJECTIVES, [rcm])
    rng = np.random.default_rng(5)
    q = home.copy()
    velocity = np.zeros(3)
    worst = 0.0
    for _ in range(3000):
        velocity = 0.98 * velocity + 0.02 * rng.normal(size=3) * 0.02  # about 10 mm/s, wandering
        solution = ctl.step(q, Targets(tip=np.r_[velocity * 1e-3, 0, 0, 0]))
        assert solution.status is SolveStatus.OPTIMAL
        q = q + solution.dq
        tip, rotation = tip_position(model, data, frame, q)
        axis = rotation[:, 2]
        offset = port - tip
        lateral = offset - (offset @ axis) * axis
        worst = max(worst, float(np.linalg.norm(lateral)))
    moved = float(np.linalg.norm(tip - tip_position(model, data, frame, home)[0]))
    assert moved > 0.001  # the tip did travel
    assert worst <= np.sqrt(2) * tolerance + 1e-6  # the square polyhedron's corner, plus linearization


def test_shaft_stays_off_the_sinus_wall() -> None:
    model, home = MODELS["arm"]
    data, frame = model.createData(), model.getFrameId("tool_tip")
    tip, _ = tip_position(model, data, frame, home)
    cavity = sinus_cavity(seed=1, subdivisions=5)
    vertices = cavity.vertices.copy()
    bottom = vertices[np.argmin(vertices[:, 2])]
    vertices += tip - bottom - [0, 0, 0.002]  # the floor 2 mm below the tip
    wall = MeshBoundary(
        "sinus", vertices, cavity.triangles, shaft_length=0.03, threshold=0.002, margin=0.0005
    )
    ctl = ConstrainedController(model, frame, OBJECTIVES, [wall])
    q = home.copy()
    from core.mesh import MeshQuery, TriangleMesh

    surface = MeshQuery(TriangleMesh(vertices, cavity.triangles))
    closest = np.inf
    for tick in range(800):
        # Push down and sideways into the floor at 20 mm/s.
        desired = np.r_[0.02e-3 * np.array([np.cos(tick / 200), np.sin(tick / 200), -1.0]), 0, 0, 0]
        solution = ctl.step(q, Targets(tip=desired))
        q = q + solution.dq
        tip, _ = tip_position(model, data, frame, q)
        closest = min(closest, surface.signed_distance(tip))
    assert closest > 0.0005 - 2e-5  # the margin, up to linearization on a curved, faceted wall
    assert closest < 0.0006  # and it did press against it
