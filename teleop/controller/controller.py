"""The constrained slave controller: one QP per cycle (seed slides 36-39, 55-57, 69-80, 86-89).

The controller owns its objectives and constraints; a caller runs `step(q, targets)` each
cycle. The QP is assembled by the one `Assembler` into preallocated buffers and solved with
daqp directly or, for every other solver, through qpsolvers from the same buffers;
`problem()` gives the stacked `ControlProblem` of the last cycle, for inspection.

Decision variables x = [q_dot; s / dt]: joint VELOCITIES (rad/s or m/s; the increment is
dq = q_dot dt, a tangent vector of model.nv coordinates that the caller applies with
pin.integrate(model, q, dq), so models with nq != nv work) and one slack per soft row.
Velocity units keep the solution far above the tolerances of first-order solvers (in
increment units, ~6e-4 rad, OSQP's error is as large as the solution: docs/references.md,
"QP solvers").

    minimize   sum_i ||W_i (A_i dq - b_i)||^2 + sum_j eta_j s_j^2   (scaled by 1/dt^2)
    subject to H J dq >= h              (hard rows)
               H J dq + s >= h, 0 <= s <= s_up   (soft rows)
               joint position and velocity limits as bounds on q_dot (slide 86, `limits`)

Constraint rows come normalized (unit coefficient rows on the tip twist, see `constraints`), so
G = -H J and h' = -h / dt need no further scaling: the solver's tolerance is in m/s (or rad/s)
of tip motion on every row.

`active` lists the rows of the solver's final active set: those with a nonzero multiplier
(daqp reports it exactly; for other solvers, multipliers above ACTIVE_TOLERANCE count).

Starting outside a joint limit is recovered, not failed (Pink #206): that joint's bounds both
point back toward the range, at most at the velocity limit. A failed or infeasible solve
never raises: it returns the soft relaxation (every hard row made soft at a steep cost, status
RELAXED) or, if that fails too, zero velocity (status HELD); the caller counts those. Only daqp
solves the relaxed problem today: quadprog and OSQP (through qpsolvers) fail on its 1e9 slack
costs, so with them an infeasible cycle holds.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple

import daqp
import numpy as np
import pinocchio as pin
import qpsolvers

from teleop.controller.assembler import RELAXED_COST, Assembler, QpBuffers
from teleop.controller.constraints import Constraint
from teleop.controller.objectives import Objective, Targets
from teleop.controller.state import CycleState

__all__ = ["RELAXED_COST", "ConstrainedController", "ControlProblem", "ControlSolution", "SolveStatus"]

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
    """Objectives and constraints over a pinocchio model with a tip frame, solved each cycle.
    `constraints` keeps the order of the stacked rows (the fixed ones first)."""

    def __init__(
        self,
        model: pin.Model,
        tip_frame: int,
        objectives: Sequence[Objective] = (),
        constraints: Sequence[Constraint] = (),
        *,
        dt: float = 0.001,
        solver: str = "daqp",
        solver_settings: dict | None = None,
        limit_gain: float = 1.0,
    ) -> None:
        """`dt` (s): the cycle period. `limit_gain` in (0, 1]: the share of the distance to a
        joint position limit that one cycle may cover (1: right up to it; Pink's default is 0.5)."""
        if not 0.0 < limit_gain <= 1.0:
            raise ValueError(f"limit_gain: expected a number in (0, 1], got {limit_gain!r}")
        if solver not in qpsolvers.available_solvers:
            raise ValueError(f"solver: {solver!r} is not installed; available: {qpsolvers.available_solvers}")
        if not dt > 0.0:
            raise ValueError(f"dt: expected a period > 0 s, got {dt!r}")
        self.model, self.dt, self.solver, self.limit_gain = model, dt, solver, limit_gain
        self.state = CycleState(model, tip_frame)
        # daqp's default primal tolerance (1e-6 in q_dot, 1e-9 rad per cycle) is tightened so
        # that constraint rows hold to 1e-9 in their own units after a step.
        defaults = {"daqp": {"primal_tol": 1e-12}}.get(solver, {})
        self.solver_settings = {**defaults, **(solver_settings or {})}
        # The relaxed problem violates rows by design; at slack costs of 1e9, a 1e-12 tolerance
        # makes daqp cycle to its iteration limit, so it is solved at the solver's own defaults.
        self.relaxed_settings = dict(solver_settings or {})
        self.multiplier_tolerance = 0.0 if solver == "daqp" else ACTIVE_TOLERANCE
        self._assembler = Assembler(self.state, objectives, constraints, dt, limit_gain)
        self.objectives, self.constraints = self._assembler.objectives, self._assembler.constraints
        self._solve = self._solve_daqp if solver == "daqp" else self._solve_qpsolvers
        self._last: QpBuffers | None = None

    def joint_bounds(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds on q_dot (nv,) at q (nq,): the assembler's (`limits.JointBounds`,
        slide 86), as new arrays. Inside the range, lower <= 0 <= upper; outside a limit both
        point back toward the range, at most at the velocity limit. A joint with nq != nv
        (continuous, free flyer) has no position bound, only its velocity limit."""
        return self._assembler.joint_bounds(q)

    def step(self, q: np.ndarray, targets: Targets) -> ControlSolution:
        """Assemble and solve at q, with the documented fall-backs; never raises for
        infeasibility: a failed solve is retried relaxed (RELAXED), then held (HELD, dq = 0)."""
        assembler = self._assembler
        assembler.assemble(q, targets)
        solution = self._solve(assembler.qp, SolveStatus.OPTIMAL)
        if solution is not None:
            return solution
        assembler.relax()
        solution = self._solve(assembler.relaxed, SolveStatus.RELAXED)
        if solution is not None:
            return solution
        zero = np.zeros(assembler.n)
        return ControlSolution(zero, zero, SolveStatus.HELD, assembler.build_us, 0.0)

    def _solve_daqp(self, qp: QpBuffers, status: SolveStatus) -> ControlSolution | None:
        """daqp with the bounds as its first rows: the solver qpsolvers would call, without its
        5-10 us of conversions per cycle."""
        self._last = qp
        start = time.perf_counter()
        settings = self.solver_settings if qp is self._assembler.qp else self.relaxed_settings
        x, _, exitflag, info = daqp.solve(qp.P, qp.c, qp.A, qp.upper, qp.lower, **settings)
        solve_us = (time.perf_counter() - start) * 1e6
        if exitflag < 1 or not math.isfinite(sum(x.tolist())):  # NaN and inf propagate
            return None
        active = info["lam"][qp.size :].nonzero()[0] if qp.rows else _NO_ACTIVE_ROWS
        return self._solution(qp, x, active, status, solve_us)

    def _solve_qpsolvers(self, qp: QpBuffers, status: SolveStatus) -> ControlSolution | None:
        self._last = qp
        rows, size = qp.rows, qp.size
        start = time.perf_counter()
        np.negative(qp.A, out=qp.G)
        np.negative(qp.lower[size:], out=qp.h)
        problem = qpsolvers.Problem(
            qp.P, qp.c, qp.G if rows else None, qp.h if rows else None, lb=qp.lower[:size], ub=qp.upper[:size]
        )
        settings = self.solver_settings if qp is self._assembler.qp else self.relaxed_settings
        solution = qpsolvers.solve_problem(problem, solver=self.solver, **settings)
        solve_us = (time.perf_counter() - start) * 1e6
        x = solution.x if solution.found else None
        if x is None or not np.isfinite(x).all():
            return None
        multipliers = solution.z if rows and solution.z is not None else np.zeros(rows)
        active = np.flatnonzero(np.abs(multipliers) > self.multiplier_tolerance)
        return self._solution(qp, x, active, status, solve_us)

    def _solution(
        self, qp: QpBuffers, x: np.ndarray, active: np.ndarray, status: SolveStatus, solve_us: float
    ) -> ControlSolution:
        assembler, n = self._assembler, qp.n
        scaled = x * self.dt  # [dq; slack (m)] in one product
        if qp.slack_rows:
            q_dot, dq, slack = x[:n], scaled[:n], scaled[n:]
        else:
            q_dot, dq, slack = x, scaled, _NO_SLACK_VALUES
        return ControlSolution(
            dq,
            q_dot,
            status,
            assembler.build_us,
            solve_us,
            assembler.labels(),
            active,
            assembler.slack_labels(qp),
            slack,
        )

    def problem(self) -> ControlProblem:
        """The stacked QP of the last cycle (the relaxed one if the cycle relaxed), in the
        form G x <= h, lb <= x <= ub, without padding rows (nor their slacks): copies, for
        inspection."""
        if self._last is None:
            raise RuntimeError("problem(): no cycle has run yet")
        qp, assembler = self._last, self._assembler
        labels = assembler.labels()
        rows = [r for r in range(qp.rows) if labels[r] is not None]
        slack_columns = [qp.n + j for j, r in enumerate(qp.slack_rows) if labels[r] is not None]
        columns = np.r_[np.arange(qp.n), slack_columns].astype(int)
        renumbered = {r: i for i, r in enumerate(rows)}
        return ControlProblem(
            qp.P[np.ix_(columns, columns)],
            qp.c[columns],
            -qp.A[np.ix_(rows, columns)],
            -qp.lower[qp.size :][rows],
            qp.lower[columns],
            qp.upper[columns],
            tuple(labels[r] for r in rows),
            tuple(renumbered[r] for r in qp.slack_rows if labels[r] is not None),
            qp.n,
            self.dt,
            assembler.build_us,
        )
