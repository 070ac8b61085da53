"""The controller's one assembler builds and solves the QP of the reference oracle (the
list-stacking build of tests/qp_reference.py), falls back as documented, and lets objectives
declare what it precomputes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import qp_reference as reference
from hypothesis import given, settings
from hypothesis import strategies as st

from sims.phantoms import sinus_cavity
from sims.robots import ARM_HOME
from sims.urdf import iiwa_tool_urdf
from teleop.controller import (
    BoundaryPlanes,
    ConstrainedController,
    JointMotion,
    MeshBoundary,
    MoveAlongCurve,
    PoseTracking,
    PostureTarget,
    RemoteCenterOfMotion,
    SlaveCollision,
    Softness,
    SolveStatus,
    StayFromJointLimits,
    StayOnPoint,
    StayWithinSphere,
    Targets,
    TipTracking,
)
from teleop.controller.state import CycleState

MODEL = pin.buildModelFromXML(iiwa_tool_urdf())
TIP = MODEL.getFrameId("tool_tip")
OBJECTIVES = [TipTracking(1.0, 0.1), JointMotion(0.01)]


def home_tip() -> tuple[np.ndarray, np.ndarray]:
    data = MODEL.createData()
    pin.framesForwardKinematics(MODEL, data, ARM_HOME)
    return data.oMf[TIP].translation.copy(), data.oMf[TIP].rotation[:, 2].copy()


def every_kind() -> list:
    """One constraint of each way of writing rows: soft fixed, fixed, dynamic, soft dynamic,
    and a mesh boundary with a varying row count (padded rows)."""
    tip, axis = home_tip()
    cavity = sinus_cavity(seed=0, subdivisions=4)
    vertices = cavity.vertices + (tip - cavity.vertices[np.argmin(cavity.vertices[:, 2])] - [0, 0, 0.001])
    return [
        BoundaryPlanes(
            "floor", np.array([tip - [0, 0, 5e-4]]), np.array([[0.0, 0, 1]]), soft=Softness(10.0, 1e-4)
        ),
        RemoteCenterOfMotion("rcm", tip - 0.015 * axis, 0.0005, 0.03),
        StayWithinSphere("ball", tip, 0.003),
        SlaveCollision("other", tip + np.array([[0.004, 0, 0], [0, 0.004, 0]]), np.zeros((2, 3)), 0.002),
        MeshBoundary("sinus", vertices, cavity.triangles, 0.03, max_rows=8),
    ]


def motion(tick: int) -> Targets:
    return Targets(tip=np.r_[2e-5 * np.array([np.cos(tick / 30), np.sin(tick / 30), -1.0]), 0, 0, 0])


def test_assembler_solves_the_reference_problem_along_a_motion() -> None:
    controller = ConstrainedController(MODEL, TIP, OBJECTIVES, every_kind())
    q, met_the_wall = ARM_HOME.copy(), False
    for tick in range(300):
        expected = reference.step(controller, q, motion(tick))
        found = controller.step(q, motion(tick))
        np.testing.assert_allclose(found.dq, expected.dq, rtol=0, atol=1e-12)
        assert found.active == expected.active
        assert found.slack.keys() == expected.slack.keys()
        met_the_wall |= any(label.startswith("sinus") for label in found.active)
        q = q + expected.dq
    assert met_the_wall  # the padded, varying rows took part


def test_problem_is_the_reference_stack_without_padding_rows() -> None:
    controller = ConstrainedController(MODEL, TIP, OBJECTIVES, every_kind())
    q = ARM_HOME.copy()
    for tick in range(120):  # until the mesh writes some but not all of its 8 rows
        q = q + controller.step(q, motion(tick)).dq
    expected = reference.build(controller, q, motion(120))
    controller.step(q, motion(120))
    problem = controller.problem()
    mesh_rows = sum(label.startswith("sinus") for label in problem.row_labels)
    assert 0 < mesh_rows < 8
    assert problem.row_labels == expected.row_labels
    assert problem.slack_rows == expected.slack_rows
    for name in ("P", "c", "G", "h", "lb", "ub"):
        np.testing.assert_allclose(getattr(problem, name), getattr(expected, name), rtol=1e-13, atol=1e-9)


def conflicting_points(soft: Softness | None = None) -> list:
    tip, _ = home_tip()  # 10 mm apart, in one 1 ms cycle
    return [StayOnPoint("here", tip, soft=soft), StayOnPoint("there", tip + [0.01, 0, 0], soft=soft)]


def test_infeasible_hard_rows_are_relaxed_as_the_reference_relaxes_them() -> None:
    controller = ConstrainedController(MODEL, TIP, OBJECTIVES, conflicting_points())
    targets = Targets()
    found = controller.step(ARM_HOME, targets)
    assert found.status is SolveStatus.RELAXED
    expected = reference.step(controller, ARM_HOME, targets)
    assert expected.status is SolveStatus.RELAXED
    np.testing.assert_allclose(found.dq, expected.dq, rtol=0, atol=1e-9)
    # Every row has its slack now, and the two fixtures share the violation: the tip moves
    # toward "there" as far as the joints go, short of the midpoint.
    problem = controller.problem()
    assert len(problem.slack_rows) == len(problem.h) == 12
    assert set(found.slack) == set(problem.row_labels)
    lower, upper = controller.joint_bounds(ARM_HOME)
    assert np.all(found.q_dot >= lower - 1e-9) and np.all(found.q_dot <= upper + 1e-9)
    moved_x = controller.state.jacobian[0] @ found.dq
    assert 0.0 < moved_x < 0.005


def test_relaxation_that_fails_too_holds_still() -> None:
    # Soft rows keep their slack limits when relaxed: 1 um of slack cannot bridge 10 mm.
    controller = ConstrainedController(MODEL, TIP, OBJECTIVES, conflicting_points(Softness(1.0, 1e-6)))
    found = controller.step(ARM_HOME, Targets())
    assert found.status is SolveStatus.HELD
    assert reference.step(controller, ARM_HOME, Targets()).status is SolveStatus.HELD
    np.testing.assert_array_equal(found.dq, np.zeros(MODEL.nv))
    np.testing.assert_array_equal(found.q_dot, np.zeros(MODEL.nv))
    assert found.active == () and found.slack == {}


def test_a_non_finite_target_holds_still() -> None:
    controller = ConstrainedController(MODEL, TIP, OBJECTIVES, conflicting_points()[:1])
    found = controller.step(ARM_HOME, Targets(tip=np.full(6, np.nan)))
    assert found.status is SolveStatus.HELD
    np.testing.assert_array_equal(found.dq, np.zeros(MODEL.nv))
    # and the next, finite cycle is optimal again
    assert controller.step(ARM_HOME, Targets()).status is SolveStatus.OPTIMAL


class Undeclared(StayFromJointLimits):
    """The same objective without its declaration: the assembler builds its term each cycle."""

    def precompute(self, nv: int) -> None:
        return None


def test_a_declared_constant_hessian_gives_the_undeclared_solution() -> None:
    lower, upper = MODEL.lowerPositionLimit, MODEL.upperPositionLimit
    declared = ConstrainedController(MODEL, TIP, [*OBJECTIVES, StayFromJointLimits(lower, upper, 0.5, 0.1)])
    generic = ConstrainedController(MODEL, TIP, [*OBJECTIVES, Undeclared(lower, upper, 0.5, 0.1)])
    q = ARM_HOME.copy()
    for tick in range(50):
        expected = generic.step(q, motion(tick))
        np.testing.assert_allclose(declared.step(q, motion(tick)).dq, expected.dq, rtol=0, atol=1e-12)
        q = q + expected.dq
    # The term pulls toward mid-range: it changed the motion.
    free = ConstrainedController(MODEL, TIP, OBJECTIVES).step(q, motion(50)).dq
    assert np.abs(declared.step(q, motion(50)).dq - free).max() > 1e-6


def test_pose_and_posture_objectives_solve_pinks_problem() -> None:
    """Runs where the bench extra (pin-pink) is installed; the benchmark checks it too."""
    pink = pytest.importorskip("pink")
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask, PostureTask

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
    objectives = [PoseTracking(pin.SE3.Identity(), 1.0, 0.5), PostureTarget(np.zeros(MODEL.nq), 1e-3)]
    ours = ConstrainedController(MODEL, TIP, objectives, dt=1e-3, limit_gain=0.5)
    found = ours.step(ARM_HOME, Targets(pose=target, posture=ARM_HOME))  # the targets override
    np.testing.assert_allclose(found.q_dot, expected, atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-0.05, 0.05), min_size=7, max_size=7),
    st.integers(1, 5),
    st.sampled_from([0.0, 0.01]),
    st.booleans(),
    st.integers(0, 2**31 - 1),
)
def test_slave_collision_rows_in_floats_are_the_array_rows(offset, points, shaft_point, moving, seed) -> None:
    """`SlaveCollision.write` (plain floats) against `reference_write` (numpy), at random
    configurations, other slaves' points and motions, on the tip and on a shaft point."""
    rng = np.random.default_rng(seed)
    state = CycleState(MODEL, TIP)
    state.update(ARM_HOME + np.array(offset))
    others = state.tip_position + rng.uniform(-0.02, 0.02, (points, 3))
    motions = rng.uniform(-1e-4, 1e-4, (points, 3)) if moving else np.zeros((points, 3))
    collision = SlaveCollision("other", others, motions, 0.005, shaft_point=shaft_point)
    found, expected = np.zeros((points, 6)), np.zeros((points, 6))
    found_bound, expected_bound = np.zeros(points), np.zeros(points)
    assert collision.write(state, found, found_bound) == collision.reference_write(
        state, expected, expected_bound
    )
    np.testing.assert_allclose(found, expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(found_bound, expected_bound, rtol=0, atol=1e-15)
    # The same operations in the same order on the tip (the shaft's cross product and the
    # motion's dot product are summed in another order by numpy): bit for bit there.
    if not shaft_point:
        np.testing.assert_array_equal(found, expected)
        if not moving:
            np.testing.assert_array_equal(found_bound, expected_bound)


@pytest.mark.parametrize("shaft_point", [0.0, 0.01])
@pytest.mark.parametrize("moving", [False, True])
def test_slave_collision_on_an_other_point_is_the_array_rows(shaft_point, moving) -> None:
    """At distance 0 (the tool point on an other-slave point) `write` gives what
    `reference_write` gives (numpy's 0/0: a NaN row, the bound as it falls), not an exception;
    the other rows unchanged. Written through a strided view too (not into a copy)."""
    state = CycleState(MODEL, TIP)
    state.update(ARM_HOME)
    point = state.tip_position - shaft_point * state.tool_axis
    others = np.array([point, point + [0.003, 0.0, 0.0]])
    motions = np.full((2, 3), 1e-5) if moving else np.zeros((2, 3))
    collision = SlaveCollision("other", others, motions, 0.005, shaft_point=shaft_point)
    expected, expected_bound = np.zeros((2, 6)), np.zeros(2)
    with np.errstate(invalid="ignore"):  # numpy's 0/0, as the loop runs it
        collision.reference_write(state, expected, expected_bound)
    assert np.isnan(expected[0, :3]).all() and not np.isnan(expected[1]).any()
    wide, bound = np.zeros((2, 12)), np.zeros(2)
    found = wide[:, ::2]  # not contiguous
    assert collision.write(state, found, bound) == 2
    np.testing.assert_array_equal(wide[:, ::2], expected)
    np.testing.assert_array_equal(bound, expected_bound)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([1e-5, 2e-4, 1e-3]))
def test_curve_nearest_segment_among_candidates_is_the_global_one(seed, step) -> None:
    """`MoveAlongCurve.nearest_segment` (among candidates near the anchor) is the reference's
    search of every segment, along a random walk of the tip about a wavy curve that comes back
    near itself (equal distances at the vertices included), with jumps and a non-finite tip."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, 300)
    curve = np.stack((0.05 * t, 0.004 * np.sin(40 * t), 0.002 * np.cos(25 * t)), axis=1)
    wire = MoveAlongCurve("wire", curve)
    tip = curve[rng.integers(len(curve))] + rng.uniform(-0.003, 0.003, 3)
    for tick in range(400):
        if tick % 97 == 96:
            tip = curve[rng.integers(len(curve))] + rng.uniform(-0.003, 0.003, 3)  # a jump
        tip = tip + rng.normal(0.0, step, 3)
        if tick % 50 == 0:
            tip = curve[rng.integers(len(curve))].copy()  # on a vertex: two segments as near
        assert wire.nearest_segment(tip) == wire.nearest_segment_reference(tip)
    for far in (np.full(3, np.nan), np.array([1e160, 0.0, 0.0]), np.array([-1e200, 1e200, 0.0])):
        assert wire.nearest_segment(far) == wire.nearest_segment_reference(far)  # no OverflowError
        assert wire.nearest_segment(tip) == wire.nearest_segment_reference(tip)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-0.5, 0.5), min_size=7, max_size=7), st.integers(0, 2**31 - 1))
def test_pose_tracking_term_is_its_reference(offset, seed) -> None:
    """`PoseTracking.term` (Jlog6 folded with diag(R^T, R^T) J, returned as (-A, -b)) is
    `reference_term` (-Jlog6 J_body, b) negated, to rounding, for random targets."""
    rng = np.random.default_rng(seed)
    state = CycleState(MODEL, TIP)
    state.update(ARM_HOME + np.array(offset))
    target = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.2)
    objective = PoseTracking(target, 1.0, 0.5, gain=0.7)
    for targets in (Targets(), Targets(pose=pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3)))):
        term, reference_term = objective.term(state, targets), objective.reference_term(state, targets)
        scale = np.abs(reference_term.matrix).max()
        np.testing.assert_allclose(term.matrix, -reference_term.matrix, rtol=0, atol=1e-12 * scale)
        np.testing.assert_array_equal(term.target, -reference_term.target)
        np.testing.assert_array_equal(term.weights, reference_term.weights)
