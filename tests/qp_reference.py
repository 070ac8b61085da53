"""The reference oracle of the controller's assembler: the QP stacked from lists, readable and
slow, as the controller built it before the one assembler (`teleop.controller.assembler`). The
tests check that the assembler's problem and solutions are this one's.

Rows follow `controller.constraints` (the assembler's order: fixed constraints first)."""

from __future__ import annotations

import time

import daqp
import numpy as np
import qpsolvers

from teleop.controller import ConstrainedController, ControlProblem, ControlSolution, SolveStatus, Targets
from teleop.controller.assembler import RELAXED


def build(controller: ConstrainedController, q: np.ndarray, targets: Targets, relax_hard: bool = False):
    """Stack the controller's objectives and constraints at q (every hard row soft at the
    relaxed cost when `relax_hard`)."""
    start = time.perf_counter()
    state = controller.state
    state.update(q)
    n, dt = controller.model.nv, controller.dt
    terms = [objective.term(state, targets) for objective in controller.objectives]
    constraints = controller.constraints
    blocks = [constraint.rows(state) for constraint in constraints]
    counts = [len(rows.bound) for rows in blocks]
    soft_blocks = [
        (i, constraint.soft or RELAXED)
        for i, constraint in enumerate(constraints)
        if (constraint.soft is not None or relax_hard) and counts[i]
    ]
    offsets = np.cumsum([0, *counts]).tolist()
    slack_rows = tuple(r for i, _ in soft_blocks for r in range(offsets[i], offsets[i + 1]))
    size = n + len(slack_rows)

    # ||W (A dq - b)||^2 = dt^2 ||W (A q_dot - b / dt)||^2, divided by dt^2.
    P, c = np.zeros((size, size)), np.zeros(size)
    for term in terms:
        weighted_t = term.matrix.T * (term.weights * term.weights)  # A^T W^2
        P[:n, :n] += 2.0 * (weighted_t @ term.matrix)
        c[:n] += (-2.0 / dt) * (weighted_t @ term.target)

    rows = offsets[-1]
    G, h = np.zeros((rows, size)), np.zeros(rows)
    if rows:
        G[:, :n] = -np.concatenate([b.matrix for b in blocks])
        h = np.concatenate([b.bound for b in blocks]) * (-1.0 / dt)
    lower, upper = controller.joint_bounds(q)
    lb, ub = np.zeros(size), np.zeros(size)
    lb[:n], ub[:n] = lower, upper
    # Slacks in velocity units too, sigma = s / dt, so eta s^2 / dt^2 = eta sigma^2.
    k = n
    for i, softness in soft_blocks:
        for r in range(offsets[i], offsets[i + 1]):
            P[k, k] = 2.0 * softness.cost
            G[r, k] = -1.0
            ub[k] = softness.slack_limit / dt
            k += 1
    labels = tuple(label for b in blocks for label in b.labels)
    build_us = (time.perf_counter() - start) * 1e6
    return ControlProblem(P, c, G, h, lb, ub, labels, slack_rows, n, dt, build_us)


def solve(
    controller: ConstrainedController, problem: ControlProblem, relaxed: bool = False
) -> ControlSolution | None:
    """Solve one problem with the controller's solver (daqp directly, the others through
    qpsolvers) and its settings (for a relaxed problem, its relaxed ones); None when the solver
    finds no solution."""
    settings = controller.relaxed_settings if relaxed else controller.solver_settings
    start = time.perf_counter()
    rows = len(problem.h)
    if controller.solver == "daqp":
        x, _, exitflag, info = daqp.solve(
            problem.P,
            problem.c,
            problem.G,
            np.concatenate((problem.ub, problem.h)),
            np.concatenate((problem.lb, np.full(rows, -1e30))),
            **settings,
        )
        x, multipliers = (x, info["lam"][len(problem.ub) :]) if exitflag >= 1 else (None, None)
    else:
        qp = qpsolvers.Problem(
            problem.P,
            problem.c,
            problem.G if rows else None,
            problem.h if rows else None,
            lb=problem.lb,
            ub=problem.ub,
        )
        solution = qpsolvers.solve_problem(qp, solver=controller.solver, **settings)
        x = solution.x if solution.found else None
        multipliers = solution.z if rows and solution.z is not None else np.zeros(rows)
    solve_us = (time.perf_counter() - start) * 1e6
    if x is None or not np.isfinite(x).all():
        return None
    n, labels = problem.dof, problem.row_labels
    return ControlSolution(
        x[:n] * problem.dt,
        x[:n],
        SolveStatus.OPTIMAL,
        problem.build_us,
        solve_us,
        labels,
        np.flatnonzero(np.abs(multipliers) > controller.multiplier_tolerance),
        tuple(labels[row] for row in problem.slack_rows),
        x[n:] * problem.dt,
    )


def step(controller: ConstrainedController, q: np.ndarray, targets: Targets) -> ControlSolution:
    """Build and solve, then the relaxed problem, then hold: the controller's fall-backs."""
    solution = solve(controller, build(controller, q, targets))
    if solution is not None:
        return solution
    solution = solve(controller, build(controller, q, targets, relax_hard=True), relaxed=True)
    if solution is not None:
        return solution._replace(status=SolveStatus.RELAXED)
    zero = np.zeros(controller.model.nv)
    return ControlSolution(zero, zero, SolveStatus.HELD, 0.0, 0.0)
