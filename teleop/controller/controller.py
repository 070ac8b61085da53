"""The constrained slave controller: one QP per cycle (seed slides 36-39, 55-57, 69-80, 86-89).

Decision variables x = [q_dot; s / dt]: joint VELOCITIES (rad/s or m/s; the increment is
dq = q_dot dt) and one slack per soft row. Velocity units keep the solution far above the
tolerances of first-order solvers (in increment units, ~6e-4 rad, OSQP's error is as large as
the solution: docs/references.md, "QP solvers").

    minimize   sum_i ||W_i (A_i dq - b_i)||^2 + sum_j eta_j s_j^2   (scaled by 1/dt^2)
    subject to H J dq >= h              (hard rows)
               H J dq + s >= h, 0 <= s <= s_up   (soft rows)
               joint position and velocity limits as bounds on q_dot (slide 86)

Constraint rows come normalized (unit coefficient rows on the tip twist, see `constraints`), so
G = -H J and h' = -h / dt need no further scaling: the solver's tolerance is in m/s (or rad/s)
of tip motion on every row.

`active` lists the rows of the solver's final active set: those with a nonzero multiplier
(daqp reports it exactly; for other solvers, multipliers above ACTIVE_TOLERANCE count).

Starting outside a joint limit is recovered, not failed (Pink #206): that joint's bounds both
point back toward the range, at most at the velocity limit. A failed or infeasible solve never raises: it
returns the soft relaxation (every hard row made soft at a steep cost, status RELAXED) or, if
that fails too, zero velocity (status HELD); the caller counts those.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple

import daqp
import numpy as np
import pinocchio as pin
import qpsolvers

from teleop.controller.constraints import Constraint, Softness
from teleop.controller.objectives import Term
from teleop.controller.state import CycleState

RELAXED_COST = 1e9  # per (row unit)^2: steeper than any configured soft layer
_RELAXED = Softness(RELAXED_COST, np.inf)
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


_NO_ACTIVE_ROWS = np.zeros(0, dtype=np.intp)
_NO_SLACK_VALUES = np.zeros(0)
_NO_ACTIVE_ROWS.flags.writeable = _NO_SLACK_VALUES.flags.writeable = False  # shared defaults


class ControlSolution(NamedTuple):
    """One cycle's answer, immutable. `active` (labels of the rows with a nonzero multiplier)
    and `slack` (label -> slack, m) are derived on demand from `active_rows` and
    `slack_values`, so a 1 kHz loop that only counts them never builds label tuples. A named
    tuple rather than a frozen dataclass: it is built every cycle, in a quarter of the time."""

    dq: np.ndarray
    q_dot: np.ndarray
    status: SolveStatus
    build_us: float
    solve_us: float
    row_labels: Sequence[str | None] = ()
    active_rows: np.ndarray = _NO_ACTIVE_ROWS  # into row_labels
    slack_labels: Sequence[str | None] = ()  # None: a padding row
    slack_values: np.ndarray = _NO_SLACK_VALUES  # m, one per soft row

    @property
    def active(self) -> tuple[str, ...]:
        labels = self.row_labels
        return tuple(label for label in map(labels.__getitem__, self.active_rows.tolist()) if label)

    @property
    def slack(self) -> dict[str, float]:
        pairs = zip(self.slack_labels, self.slack_values.tolist(), strict=True)
        return {label: value for label, value in pairs if label is not None}

    @property
    def max_slack(self) -> float:
        return float(self.slack_values.max()) if len(self.slack_values) else 0.0


class ConstrainedController:
    """Objectives and constraints over a pinocchio model with a tip frame."""

    def __init__(
        self,
        model: pin.Model,
        tip_frame: int,
        dt: float = 0.001,
        solver: str = "daqp",
        solver_settings: dict | None = None,
        limit_gain: float = 1.0,
    ) -> None:
        """`limit_gain` in (0, 1]: the share of the distance to a joint position limit that one
        cycle may cover (1: right up to it; Pink's default is 0.5)."""
        if not 0.0 < limit_gain <= 1.0:
            raise ValueError(f"limit_gain: expected a number in (0, 1], got {limit_gain!r}")
        self.limit_gain = limit_gain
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
        self.multiplier_tolerance = 0.0 if solver == "daqp" else ACTIVE_TOLERANCE
        self.lower = model.lowerPositionLimit.copy()
        self.upper = model.upperPositionLimit.copy()
        self.velocity_limit = model.velocityLimit.copy()
        self._minus_velocity_limit = -self.velocity_limit

    def joint_bounds(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on q_dot: the position limits over one cycle (times `limit_gain`), both
        clipped to the velocity limits. Inside the range, lower <= 0 <= upper. Outside a limit
        both bounds point back toward the range: the joint must return by `limit_gain` of
        its excess per cycle, at most at its velocity limit (recovery, not infeasibility)."""
        v, scale = self.velocity_limit, self.limit_gain / self.dt
        lower = np.clip((self.lower - q) * scale, self._minus_velocity_limit, v)
        upper = np.clip((self.upper - q) * scale, self._minus_velocity_limit, v)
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
        blocks = [constraint.rows(state) for constraint in constraints]
        counts = [len(rows.bound) for rows in blocks]
        soft_blocks = [
            (i, constraint.soft or _RELAXED)
            for i, constraint in enumerate(constraints)
            if (constraint.soft is not None or relax_hard) and counts[i]
        ]
        offsets = [0]
        for count in counts:
            offsets.append(offsets[-1] + count)
        slack_rows = tuple(r for i, _ in soft_blocks for r in range(offsets[i], offsets[i + 1]))
        size = n + len(slack_rows)

        # The objective in increments, ||W (A dq - b)||^2 = dt^2 ||W (A q_dot - b / dt)||^2, is
        # divided by dt^2 so that the Hessian is O(1) (a 1e-6 Hessian defeats solver tolerances).
        if len(terms) == 1:
            matrix, target, weights = terms[0].matrix, terms[0].target, terms[0].weights
        elif not terms:
            matrix, target, weights = np.zeros((0, n)), np.zeros(0), np.zeros(0)
        else:
            matrix = np.concatenate([term.matrix for term in terms])
            target = np.concatenate([term.target for term in terms])
            weights = np.concatenate([term.weights for term in terms])
        weighted_t = matrix.T * (weights * weights)  # A^T W^2
        if size == n:
            P = 2.0 * (weighted_t @ matrix)
            c = (-2.0 / dt) * (weighted_t @ target)
        else:
            P = np.zeros((size, size))
            c = np.zeros(size)
            P[:n, :n] = 2.0 * (weighted_t @ matrix)
            c[:n] = (-2.0 / dt) * (weighted_t @ target)

        rows = int(offsets[-1])
        G = np.zeros((rows, size))
        if rows:
            H_J = np.concatenate([b.matrix for b in blocks]) if len(blocks) > 1 else blocks[0].matrix
            bound = np.concatenate([b.bound for b in blocks]) if len(blocks) > 1 else blocks[0].bound
            np.negative(H_J, out=G[:, :n])
            h = bound * (-1.0 / dt)
        else:
            h = np.zeros(0)
        lower, upper = self.joint_bounds(q)
        if size == n:
            lb, ub = lower, upper
        else:
            lb, ub = np.zeros(size), np.empty(size)
            lb[:n], ub[:n] = lower, upper
        # Slacks are in velocity units too, sigma = s / dt, so eta s^2 / dt^2 = eta sigma^2.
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

    def solve(self, problem: ControlProblem) -> ControlSolution | None:
        """Solve one problem; None when the solver finds no solution.

        daqp is called directly with the bounds as its first rows: the same solver qpsolvers
        would call, without its 5-10 us of conversions per cycle. Every other solver goes
        through qpsolvers."""
        start = time.perf_counter()
        rows = len(problem.h)
        if self.solver == "daqp":
            x, _, exitflag, info = daqp.solve(
                problem.P,
                problem.c,
                problem.G,
                np.concatenate((problem.ub, problem.h)) if rows else problem.ub,
                np.concatenate((problem.lb, np.full(rows, -1e30))) if rows else problem.lb,
                **self.solver_settings,
            )
            x, multipliers = (x, info["lam"][len(problem.ub) :]) if exitflag >= 1 else (None, None)
        else:
            solution = qpsolvers.solve_problem(
                qpsolvers.Problem(
                    problem.P,
                    problem.c,
                    problem.G if rows else None,
                    problem.h if rows else None,
                    lb=problem.lb,
                    ub=problem.ub,
                ),
                solver=self.solver,
                **self.solver_settings,
            )
            x = solution.x if solution.found else None
            multipliers = solution.z if rows and solution.z is not None else np.zeros(rows)
        solve_us = (time.perf_counter() - start) * 1e6
        if x is None or not np.isfinite(x).all():
            return None
        n, labels = problem.dof, problem.row_labels
        q_dot = x[:n]
        return ControlSolution(
            q_dot * problem.dt,
            q_dot,
            SolveStatus.OPTIMAL,
            problem.build_us,
            solve_us,
            labels,
            np.flatnonzero(np.abs(multipliers) > self.multiplier_tolerance),
            tuple(labels[row] for row in problem.slack_rows),
            x[n:] * problem.dt,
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
            return solution._replace(status=SolveStatus.RELAXED, build_us=relaxed.build_us)
        zero = np.zeros(problem.dof)
        return ControlSolution(zero, zero, SolveStatus.HELD, problem.build_us, 0.0)
