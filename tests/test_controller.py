"""The constrained slave controller: every constraint type stops a violating motion at its
boundary and leaves a respecting one alone; rows are the derivatives they claim to be."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from sims.robots import ARM_HOME
from sims.urdf import iiwa_tool_urdf, steady_hand_urdf
from teleop.controller import (
    BoundaryPlanes,
    ConstrainedController,
    JointMotion,
    MoveAlongCurve,
    MoveAlongLine,
    RemoteCenterOfMotion,
    RotateAboutLine,
    SlaveCollision,
    Softness,
    SolveStatus,
    StayOnPlane,
    StayOnPoint,
    StayWithinSphere,
    Targets,
    TipDirection,
    TipTracking,
)

ARM = pin.buildModelFromXML(iiwa_tool_urdf())
TIP = ARM.getFrameId("tool_tip")
OBJECTIVES = [TipTracking(position_weight=1.0, orientation_weight=0.1), JointMotion(0.01)]


def controller(
    constraints=(), model=ARM, solver: str = "daqp", objectives=OBJECTIVES, **settings
) -> ConstrainedController:
    return ConstrainedController(
        model,
        model.getFrameId("tool_tip"),
        objectives,
        constraints,
        dt=0.001,
        solver=solver,
        solver_settings=settings,
    )


def tip(motion) -> Targets:
    """Targets of a desired tip displacement: 3 (translation, m) or 6 values."""
    motion = np.asarray(motion, dtype=float)
    return Targets(tip=motion if motion.shape == (6,) else np.r_[motion, 0.0, 0.0, 0.0])


def weighted_least_squares(ctl: ConstrainedController, q: np.ndarray, desired: np.ndarray) -> np.ndarray:
    ctl.state.update(q)
    terms = [objective.term(ctl.state, Targets(tip=desired)) for objective in OBJECTIVES]
    normal = sum((t.matrix * t.weights[:, None] ** 2).T @ t.matrix for t in terms)
    rhs = sum((t.matrix * t.weights[:, None] ** 2).T @ t.target for t in terms)
    return np.linalg.solve(normal, rhs)


def tip_and_axis(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = ARM.createData()
    pin.framesForwardKinematics(ARM, data, q)
    return data.oMf[TIP].translation.copy(), data.oMf[TIP].rotation[:, 2].copy()


HOME_TIP, HOME_AXIS = tip_and_axis(ARM_HOME)


def constraint_cases():
    """(constraint, a desired tip motion that violates it, one that respects it)."""
    down, up, side = np.array([0, 0, -2e-4]), np.array([0, 0, 2e-4]), np.array([2e-4, 0, 0])
    return [
        (TipDirection("direction", desired=up, threshold=0.0), down, up),
        (
            BoundaryPlanes(
                "floor",
                np.array([HOME_TIP - [0, 0, 1e-4]]),
                np.array([[0.0, 0, 1]]),
                shaft_points=(0.0, 0.005),
            ),
            down,
            up,
        ),
        (StayWithinSphere("sphere", HOME_TIP + [1e-4, 0, 0], 2e-4), -side, side * 0.5),
        (StayOnPoint("point", HOME_TIP), side, np.zeros(3)),
        (MoveAlongLine("line", HOME_TIP, [0, 0, 1]), side, up),
        (
            MoveAlongCurve("curve", np.array([HOME_TIP + [0, 0, -0.01], HOME_TIP, HOME_TIP + [0, 0, 0.01]])),
            side,
            down,
        ),
        (StayOnPlane("plane", HOME_TIP, [0, 0, 1]), down, side),
        (RemoteCenterOfMotion("rcm", HOME_TIP - 0.01 * HOME_AXIS, 1e-4, 0.03), side * 3, np.zeros(3)),
        (SlaveCollision("other", HOME_TIP + [3e-3 + 1e-4, 0, 0], np.zeros(3), 3e-3, soft=None), side, -side),
    ]


CASES = constraint_cases()
IDS = [case[0].name for case in CASES]


@pytest.mark.parametrize(("constraint", "violating", "respecting"), CASES, ids=IDS)
def test_violating_motion_stops_at_the_boundary(constraint, violating, respecting) -> None:
    ctl = controller([constraint])
    q = ARM_HOME.copy()
    desired = np.r_[violating, 0.0, 0.0, 0.0]
    solution = ctl.step(q, tip(desired))
    assert solution.status is SolveStatus.OPTIMAL
    rows = constraint.rows(ctl.state)
    residual = rows.matrix @ solution.dq - rows.bound
    assert residual.min() >= -1e-9  # the linearized rows hold after the step
    assert residual.min() <= 1e-9  # and one is active: the motion was stopped at the boundary
    assert solution.active
    free = weighted_least_squares(ctl, q, desired)
    assert np.linalg.norm(solution.dq - free) > 1e-7  # the constraint changed the motion


@pytest.mark.parametrize(("constraint", "violating", "respecting"), CASES, ids=IDS)
def test_respecting_motion_is_unchanged(constraint, violating, respecting) -> None:
    ctl = controller([constraint])
    q = ARM_HOME.copy()
    desired = np.r_[respecting, 0.0, 0.0, 0.0]
    solution = ctl.step(q, tip(desired))
    free = weighted_least_squares(ctl, q, desired)
    rows = constraint.rows(ctl.state)
    # The unconstrained solution respects the rows (equality fixtures to rounding)...
    assert np.all(rows.matrix @ free - rows.bound >= -1e-15)
    # ...so the constrained one is the same motion.
    np.testing.assert_allclose(solution.dq, free, rtol=0, atol=1e-9)


FD_CASES = [case for case in CASES if not isinstance(case[0], TipDirection)]


@pytest.mark.parametrize(
    "constraint", [case[0] for case in FD_CASES], ids=[case[0].name for case in FD_CASES]
)
def test_rows_are_the_derivatives_of_their_bounds(constraint) -> None:
    # H J dq >= h(q) with h(q) = (target) - (current value): the row is -dh/dq.
    ctl = controller()
    q = ARM_HOME + np.array([0.01, -0.02, 0.03, 0.01, -0.01, 0.02, 0.01])
    if isinstance(constraint, RemoteCenterOfMotion):
        # Its lateral basis turns with the shaft; at the port (zero lateral error) that turn
        # has no first-order effect, which is where the row is exact.
        q = ARM_HOME
    ctl.state.update(q)
    rows = constraint.rows(ctl.state)
    step = 1e-6
    numeric = np.empty_like(rows.matrix)
    for i in range(ARM.nv):
        offset = np.zeros(ARM.nv)
        offset[i] = step
        ctl.state.update(q + offset)
        plus = constraint.rows(ctl.state).bound
        ctl.state.update(q - offset)
        minus = constraint.rows(ctl.state).bound
        numeric[:, i] = -(plus - minus) / (2 * step)
    np.testing.assert_allclose(rows.matrix, numeric, atol=1e-6)


def test_tip_direction_row_is_the_tip_jacobian_along_the_desired_motion() -> None:
    ctl = controller()
    ctl.state.update(ARM_HOME)
    desired = np.array([1e-4, -2e-4, 3e-4])
    row = TipDirection("d", desired).rows(ctl.state).matrix[0]
    step = 1e-6
    numeric = np.array(
        [
            (tip_and_axis(ARM_HOME + step * e)[0] - tip_and_axis(ARM_HOME - step * e)[0])
            @ desired
            / (2 * step)
            for e in np.eye(7)
        ]
    )
    # Rows are normalized: the seed's row (m^2) divided by |dP_des|.
    np.testing.assert_allclose(row, numeric / np.linalg.norm(desired), atol=1e-9)


def test_rotate_about_line_allows_only_that_rotation() -> None:
    constraint = RotateAboutLine("spin", HOME_AXIS)
    ctl = controller([constraint])
    desired = np.r_[0, 0, 0, 0.01, 0.0, 0.005]
    solution = ctl.step(ARM_HOME, tip(desired))
    rotation = ctl.state.jacobian[3:] @ solution.dq
    assert np.linalg.norm(rotation) > 1e-5  # it does spin about the axis
    np.testing.assert_allclose(np.cross(rotation, HOME_AXIS), 0.0, atol=1e-6 * np.sqrt(2) + 1e-12)


def test_soft_constraint_slack_is_zero_when_not_needed_and_bounded() -> None:
    floor = np.array([HOME_TIP - [0, 0, 1e-4]])
    soft = BoundaryPlanes("floor", floor, np.array([[0.0, 0, 1]]), soft=Softness(cost=1.0, slack_limit=5e-5))
    ctl = controller([soft])
    free = ctl.step(ARM_HOME, tip([0, 0, 5e-5]))
    assert max(free.slack.values()) == pytest.approx(0.0, abs=1e-12)
    pushed = ctl.step(ARM_HOME, tip([0, 0, -5e-4]))
    assert 0 < max(pushed.slack.values()) <= 5e-5 + 1e-12


def test_layered_soft_constraints_cost_more_deeper() -> None:
    # Preferred, safety and forbidden layers of the same floor: each steeper than the last.
    normal = np.array([[0.0, 0, 1]])

    def layer(name, depth, cost, limit):
        return BoundaryPlanes(name, np.array([HOME_TIP - [0, 0, depth]]), normal, soft=Softness(cost, limit))

    layers = [
        layer("preferred", 0.0, 1e-2, np.inf),
        layer("safety", 1e-4, 1.0, np.inf),
        layer("forbidden", 2e-4, 1e3, 1e-5),
    ]
    penetrations = []
    for count in (1, 2, 3):
        ctl = controller(layers[:count])
        solution = ctl.step(ARM_HOME, tip([0, 0, -1e-3]))
        penetrations.append(-(ctl.state.jacobian[2] @ solution.dq))
    assert penetrations[0] > penetrations[1] > penetrations[2]
    assert penetrations[2] <= 2e-4 + 1e-5 + 1e-9  # no deeper than the forbidden layer's slack


def test_polyhedron_error_shrinks_with_resolution() -> None:
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(40, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    worst = []
    for n in (3, 4, 8):
        sphere = StayWithinSphere("sphere", HOME_TIP, 1e-4, latitudes=n, longitudes=n)
        ctl = controller([sphere])
        excess = 0.0
        for direction in directions:
            solution = ctl.step(ARM_HOME, tip(1e-3 * direction))
            reached = ctl.state.jacobian[:3] @ solution.dq
            excess = max(excess, float(np.linalg.norm(reached)) - 1e-4)
        worst.append(excess)
    assert worst[0] > worst[1] > worst[2] >= -1e-12


def test_infeasible_hard_constraints_fall_back_without_raising() -> None:
    a = StayOnPoint("here", HOME_TIP)
    b = StayOnPoint("there", HOME_TIP + [0.01, 0, 0])  # 10 mm away in one 1 ms cycle
    solution = controller([a, b]).step(ARM_HOME, tip(np.zeros(6)))
    assert solution.status is SolveStatus.RELAXED  # tests/test_controller_assembler.py: the rest
    assert np.all(np.isfinite(solution.dq))


def test_start_outside_a_joint_limit_recovers() -> None:
    ctl = controller()
    q = ARM_HOME.copy()
    q[3] = ARM.upperPositionLimit[3] + 0.01  # past the limit
    solution = ctl.step(q, tip(np.zeros(6)))
    assert solution.status is SolveStatus.OPTIMAL
    assert solution.dq[3] < 0  # back toward the range
    assert abs(solution.q_dot[3]) <= ARM.velocityLimit[3] + 1e-12


@pytest.mark.parametrize("solver", ["quadprog", "osqp"])
def test_solvers_agree_on_recorded_problems(solver: str) -> None:
    settings = (
        {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 200_000, "polishing": True}
        if solver == "osqp"
        else {}
    )
    cases = [(c, v) for c, v, _ in CASES] + [(c, r) for c, _, r in CASES]
    for constraint, motion in cases:
        expected = controller([constraint]).step(ARM_HOME, tip(motion))
        found = controller([constraint], solver=solver, **settings).step(ARM_HOME, tip(motion))
        # Stated tolerance: 1e-8 rad per cycle (1e-5 rad/s), four orders under the motions here.
        np.testing.assert_allclose(found.dq, expected.dq, atol=1e-8)


def test_steady_hand_model_works_too() -> None:
    model = pin.buildModelFromXML(steady_hand_urdf())
    objectives = [TipTracking(), JointMotion(0.01)]
    q = np.zeros(model.nq)
    free_controller = controller(model=model, objectives=objectives)
    free_controller.state.update(q)
    start = free_controller.state.tip_position.copy()
    # The z stage moves at most 0.05 m/s, 50 um per cycle: put the floor within reach.
    floor = BoundaryPlanes("floor", np.array([start - [0, 0, 3e-5]]), np.array([[0.0, 0, 1]]))
    ctl = controller([floor], model=model, objectives=objectives)
    solution = ctl.step(q, tip([0, 0, -1e-3]))
    assert ctl.state.jacobian[2] @ solution.dq == pytest.approx(-3e-5, abs=1e-9)
    free = free_controller.step(q, tip([0, 0, -1e-3]))
    assert abs(free.q_dot[2]) == pytest.approx(model.velocityLimit[2], rel=1e-9)  # the speed limit binds


@pytest.mark.parametrize("constraint", [case[0] for case in CASES], ids=IDS)
def test_rows_are_unit_coefficients_on_the_tip_twist(constraint) -> None:
    # The controller's invariant: H J = C J_tip with |C_i| = 1, at any configuration.
    ctl = controller()
    ctl.state.update(ARM_HOME + np.array([0.02, -0.01, 0.03, 0.02, -0.02, 0.01, 0.05]))
    rows = constraint.rows(ctl.state)
    np.testing.assert_allclose(np.linalg.norm(rows.coefficients, axis=1), 1.0, rtol=0, atol=1e-12)
