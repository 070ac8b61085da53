"""The constrained slave controller: one QP per cycle (seed slides 36-39, 55-57, 69-80, 86-89).

Decision variables x = [q_dot; s]: joint VELOCITIES (rad/s or m/s; the increment is
dq = q_dot dt) and one slack per soft row. Velocity units keep the solution far above the
tolerances of first-order solvers (REFERENCE.md §5: in increment units, ~6e-4 rad, OSQP's
error is as large as the solution).

    minimize   sum_i ||W_i (A_i dq - b_i)||^2 + sum_j eta_j s_j^2   (scaled by 1/dt^2)
    subject to H J dq >= h              (hard rows)
               H J dq + s >= h, 0 <= s <= s_up   (soft rows)
               joint position and velocity limits as bounds on q_dot (slide 86)

Starting outside a joint limit is recovered, not failed (Pink #206): that joint's bounds become
"toward the range, at most at the velocity limit". A failed or infeasible solve never raises: it
returns the soft relaxation (every hard row made soft at a steep cost, status RELAXED) or, if
that fails too, zero velocity (status HELD); the caller counts those.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum

import numpy as np
import pinocchio as pin
import qpsolvers

from teleop.controller.constraints import Constraint, Softness
from teleop.controller.objectives import Term
from teleop.controller.state import CycleState

RELAXED_COST = 1e9  # per (row unit)^2: steeper than any configured soft layer
ACTIVE_TOLERANCE = 1e-9


class SolveStatus(Enum):
    OPTIMAL = "optimal"
    RELAXED = "relaxed"
    HELD = "held"


@dataclass(frozen=True)
class ControlProblem:
    """The stacked QP: 1/2 x^T P x + c^T x, G x <= h, lb <= x <= ub, x = [q_dot; slack / dt]."""

    P: np.ndarray
    c: np.ndarray
    G: np.ndarray
    h: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    row_labels: tuple[str, ...]
    slack_rows: tuple[int, ...]  # row index of each slack variable
    dof: int
    dt: float
    build_us: float


@dataclass(frozen=True)
class ControlSolution:
    dq: np.ndarray
    q_dot: np.ndarray
    status: SolveStatus
    active: tuple[str, ...]
    slack: dict[str, float]
    build_us: float
    solve_us: float


class ConstrainedController:
    """Objectives and constraints over a pinocchio model with a tip frame."""

    def __init__(
        self,
        model: pin.Model,
        tip_frame: int,
        dt: float = 0.001,
        solver: str = "daqp",
        solver_settings: dict | None = None,
    ) -> None:
        if solver not in qpsolvers.available_solvers:
            raise ValueError(f"solver: {solver!r} is not installed; available: {qpsolvers.available_solvers}")
        self.model = model
        self.state = CycleState(model, tip_frame)
        self.dt = dt
        self.solver = solver
        # daqp's default primal tolerance (1e-6 in q_dot, 1e-9 rad per cycle) is tightened so
        # that constraint rows hold to 1e-9 in their own units after a step.
        defaults = {"daqp": {"primal_tol": 1e-12}}.get(solver, {})
        self.solver_settings = {**defaults, **(solver_settings or {})}
        self.lower = model.lowerPositionLimit.copy()
        self.upper = model.upperPositionLimit.copy()
        self.velocity_limit = model.velocityLimit.copy()

    def joint_bounds(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on q_dot from the position limits (over one cycle) and the velocity limits."""
        v, dt = self.velocity_limit, self.dt
        lower = np.maximum(-v, (self.lower - q) / dt)
        upper = np.minimum(v, (self.upper - q) / dt)
        # Outside a limit: move back toward the range, as fast as allowed.
        below, above = q < self.lower, q > self.upper
        lower[below] = np.minimum((self.lower - q)[below] / dt, v[below])
        upper[below] = v[below]
        upper[above] = np.maximum((self.upper - q)[above] / dt, -v[above])
        lower[above] = -v[above]
        return lower, upper

    def build(
        self,
        q: np.ndarray,
        terms: list[Term],
        constraints: list[Constraint],
        relax_hard: bool = False,
    ) -> ControlProblem:
        """Stack objectives and constraints at q. `terms` come from objectives' `term(state)`
        after `self.state.update(q)`; `build` updates the state itself when it is stale."""
        start = time.perf_counter()
        state = self.state
        if state.q is not q:
            state.update(q)
        n, dt = self.model.nv, self.dt
        row_blocks, bound_blocks, labels, softness = [], [], [], []
        for constraint in constraints:
            rows = constraint.rows(state)
            row_blocks.append(rows.matrix)
            bound_blocks.append(rows.bound)
            labels.extend(rows.labels)
            soft = constraint.soft or (Softness(RELAXED_COST, np.inf) if relax_hard else None)
            softness.extend([soft] * len(rows.labels))
        slack_rows = tuple(i for i, soft in enumerate(softness) if soft is not None)
        size = n + len(slack_rows)

        # The objective in increments, ||W (A dq - b)||^2 = dt^2 ||W (A q_dot - b / dt)||^2, is
        # divided by dt^2 so that the Hessian is O(1) (a 1e-6 Hessian defeats solver tolerances);
        # slack costs get the same factor and keep their meaning against the objectives.
        P = np.zeros((size, size))
        c = np.zeros(size)
        for term in terms:
            weighted = term.matrix * term.weights[:, None]  # W A
            P[:n, :n] += 2.0 * weighted.T @ weighted
            c[:n] -= 2.0 * weighted.T @ (term.weights * term.target) / dt
        # Slacks are in velocity units too, sigma = s / dt, so eta s^2 / dt^2 = eta sigma^2.
        for k, row in enumerate(slack_rows):
            P[n + k, n + k] = 2.0 * softness[row].cost

        if row_blocks:
            H_J = np.vstack(row_blocks)
            bound = np.concatenate(bound_blocks)
        else:
            H_J, bound = np.zeros((0, n)), np.zeros(0)
        # H J dq (+ s) >= h  <=>  -(H J dt) q_dot (- s) <= -h, each row scaled to unit norm in
        # q_dot (the feasible set is unchanged) so that a solver's absolute tolerance means the
        # same for a row in m^2 (tip direction) as for one in m.
        scale = np.linalg.norm(H_J, axis=1) * dt
        scale[scale == 0.0] = 1.0
        G = np.zeros((len(bound), size))
        G[:, :n] = -H_J * (dt / scale)[:, None]
        for k, row in enumerate(slack_rows):
            G[row, n + k] = -dt / scale[row]
        bound = bound / scale
        lower, upper = self.joint_bounds(q)
        lb = np.concatenate((lower, np.zeros(len(slack_rows))))
        ub = np.concatenate((upper, [softness[row].slack_limit / dt for row in slack_rows]))
        build_us = (time.perf_counter() - start) * 1e6
        return ControlProblem(P, c, G, -bound, lb, ub, tuple(labels), slack_rows, n, dt, build_us)

    def solve(self, problem: ControlProblem) -> ControlSolution | None:
        """Solve one problem; None when the solver finds no solution."""
        start = time.perf_counter()
        x = qpsolvers.solve_qp(
            problem.P,
            problem.c,
            problem.G if len(problem.h) else None,
            problem.h if len(problem.h) else None,
            lb=problem.lb,
            ub=problem.ub,
            solver=self.solver,
            **self.solver_settings,
        )
        solve_us = (time.perf_counter() - start) * 1e6
        if x is None or not np.all(np.isfinite(x)):
            return None
        n = problem.dof
        residual = problem.G @ x - problem.h
        active = tuple(
            label for label, r in zip(problem.row_labels, residual, strict=True) if r > -ACTIVE_TOLERANCE
        )
        slack = {
            problem.row_labels[row]: float(x[n + k] * problem.dt) for k, row in enumerate(problem.slack_rows)
        }
        return ControlSolution(
            x[:n] * problem.dt, x[:n], SolveStatus.OPTIMAL, active, slack, problem.build_us, solve_us
        )

    def step(
        self, q: np.ndarray, objectives: list, targets: dict, constraints: list[Constraint]
    ) -> ControlSolution:
        """Build and solve at q, with the documented fall-backs; never raises for infeasibility.

        `objectives` are objects with `term(state)` (or `term(state, desired)` for TipTracking,
        whose desired tip displacement is `targets["tip"]`)."""
        self.state.update(q)
        terms = [
            objective.term(self.state, targets["tip"])
            if hasattr(objective, "position_weight")
            else objective.term(self.state)
            for objective in objectives
        ]
        problem = self.build(q, terms, constraints)
        solution = self.solve(problem)
        if solution is not None:
            return solution
        relaxed = self.build(q, terms, constraints, relax_hard=True)
        solution = self.solve(relaxed)
        if solution is not None:
            return ControlSolution(
                solution.dq,
                solution.q_dot,
                SolveStatus.RELAXED,
                solution.active,
                solution.slack,
                relaxed.build_us,
                solution.solve_us,
            )
        zero = np.zeros(problem.dof)
        return ControlSolution(zero, zero, SolveStatus.HELD, (), {}, problem.build_us, 0.0)
