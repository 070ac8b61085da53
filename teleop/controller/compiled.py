"""A controller cycle compiled for fixed objectives and constraints: the QP of
`ConstrainedController.build`, assembled into preallocated buffers and solved with daqp.

`build()` stays the inspectable reference; a test checks that both give the same solution. Row
counts are fixed at compile time; a constraint whose count varies (anatomy boundaries) reserves
`max_rows` and pads unused rows with an inactive row (0 q_dot <= +inf).
"""

from __future__ import annotations

import time

import daqp
import numpy as np

from teleop.controller.constraints import Constraint
from teleop.controller.controller import (
    ACTIVE_TOLERANCE,
    ConstrainedController,
    ControlSolution,
    SolveStatus,
    normalize_rows,
)
from teleop.controller.objectives import JointMotion, TipTracking

_INACTIVE = 1e30


class CompiledCycle:
    def __init__(
        self, controller: ConstrainedController, objectives: list, constraints: list[Constraint]
    ) -> None:
        if controller.solver != "daqp":
            raise ValueError(
                "a compiled cycle solves with daqp; use ConstrainedController.step for other solvers"
            )
        self.controller, self.objectives, self.constraints = controller, list(objectives), list(constraints)
        state = controller.state
        if state.q.shape[0] != controller.model.nq or not np.any(state.jacobian):
            state.update(np.clip(np.zeros(controller.model.nq), controller.lower, controller.upper))
        self.counts = [getattr(c, "max_rows", None) or len(c.rows(state).bound) for c in self.constraints]
        self.offsets = np.cumsum([0, *self.counts]).tolist()
        n = controller.model.nv
        self.soft = [(i, c.soft) for i, c in enumerate(self.constraints) if c.soft is not None]
        slack_rows = [r for i, _ in self.soft for r in range(self.offsets[i], self.offsets[i + 1])]
        self.slack_rows = tuple(slack_rows)
        rows, size = self.offsets[-1], n + len(slack_rows)
        self.n, self.rows, self.size = n, rows, size
        self.H_J = np.zeros((rows, n))
        self.bound = np.zeros(rows)
        self.G = np.zeros((rows, size))
        self.P = np.zeros((size, size))
        self.c = np.zeros(size)
        self.upper = np.zeros(size + rows)
        self.lower = np.full(size + rows, -_INACTIVE)
        self._slack_cost = np.array([2.0 * s.cost for i, s in self.soft for _ in range(self.counts[i])])
        self._slack_limit = np.array(
            [s.slack_limit / controller.dt for i, s in self.soft for _ in range(self.counts[i])]
        )
        self._slack_diagonal = (np.arange(n, size), np.arange(n, size))
        self._slack_entries = (np.array(slack_rows, dtype=int), np.arange(n, size))
        self.row_labels: list[str | None] = [None] * rows
        self._variable = [hasattr(c, "max_rows") for c in self.constraints]
        for i, constraint in enumerate(self.constraints):
            if not self._variable[i]:
                self.row_labels[self.offsets[i] : self.offsets[i + 1]] = list(constraint.rows(state).labels)
        self.build_us = 0.0
        self._dynamic = [o for o in self.objectives if not isinstance(o, JointMotion)]
        self._constant_hessian = np.zeros((n, n))
        for objective in self.objectives:
            if isinstance(objective, JointMotion):
                term = objective.term(state)
                self._constant_hessian += 2.0 * (term.matrix.T * term.weights**2) @ term.matrix

    def assemble(self, q: np.ndarray, targets: dict) -> None:
        start = time.perf_counter()
        controller, state = self.controller, self.controller.state
        state.update(q)
        n, dt = self.n, controller.dt
        P, c = self.P, self.c
        block = P[:n, :n]
        block[:] = self._constant_hessian
        c[:n] = 0.0
        # Joint-motion terms never change: their Hessian was added once at compile time.
        for objective in self._dynamic:
            term = (
                objective.term(state, targets["tip"])
                if isinstance(objective, TipTracking)
                else objective.term(state)
            )
            weighted_t = term.matrix.T * (term.weights * term.weights)
            block += 2.0 * (weighted_t @ term.matrix)
            c[:n] -= (2.0 / dt) * (weighted_t @ term.target)
        H_J, bound = self.H_J, self.bound
        for i, constraint in enumerate(self.constraints):
            a, b = self.offsets[i], self.offsets[i + 1]
            if not self._variable[i]:
                constraint.write(state, H_J[a:b], bound[a:b])
                continue
            rows = constraint.rows(state)
            k = len(rows.bound)
            H_J[a : a + k] = rows.matrix
            bound[a : a + k] = rows.bound
            H_J[a + k : b] = 0.0
            bound[a + k : b] = -_INACTIVE
            self.row_labels[a:b] = [*rows.labels, *[None] * (self.counts[i] - k)]
        if self.rows:
            inverse = normalize_rows(H_J, bound, dt, self.G[:, :n], self.upper[self.size :])
            if self.slack_rows:
                self.G[self._slack_entries] = -inverse[list(self.slack_rows)]
                P[self._slack_diagonal] = self._slack_cost
        lower, upper = controller.joint_bounds(q)
        self.lower[:n], self.upper[:n] = lower, upper
        if self.slack_rows:
            self.lower[n : self.size] = 0.0
            self.upper[n : self.size] = self._slack_limit
        self.build_us = (time.perf_counter() - start) * 1e6

    def step(self, q: np.ndarray, targets: dict) -> ControlSolution:
        """Assemble and solve; on failure the general controller's fall-backs take over."""
        self.assemble(q, targets)
        start = time.perf_counter()
        x, _, exitflag, _ = daqp.solve(
            self.P, self.c, self.G, self.upper, self.lower, **self.controller.solver_settings
        )
        solve_us = (time.perf_counter() - start) * 1e6
        if exitflag < 1 or not np.isfinite(x).all():
            return self.controller.step(q, self.objectives, targets, self.constraints)
        n, dt = self.n, self.controller.dt
        q_dot = x[:n]
        labels = self.row_labels
        active = tuple(
            labels[i]
            for i in np.flatnonzero(self.G @ x - self.upper[self.size :] > -ACTIVE_TOLERANCE)
            if labels[i]
        )
        slack = {labels[row]: float(x[n + k] * dt) for k, row in enumerate(self.slack_rows) if labels[row]}
        return ControlSolution(q_dot * dt, q_dot, SolveStatus.OPTIMAL, active, slack, self.build_us, solve_us)
