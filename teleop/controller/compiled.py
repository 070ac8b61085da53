"""A controller cycle compiled for fixed objectives and constraints: the QP of
`ConstrainedController.build`, assembled into preallocated buffers and solved with daqp.

`build()` stays the inspectable reference; a test checks that both give the same solution.
What makes the cycle cheap (about 1 us per numpy call on a small array, so calls are counted):

- every constraint row is coefficients C (6 per row, on the tip twist) times the tip Jacobian:
  constraints write C and h, and one product C @ J_tip gives all rows;
- fixed rows (`Constraint.fixed()`: world half-spaces, polyhedra, point/line/plane fixtures) have
  constant C, written once here, and h = h0 - K p_tip for all of them in one product;
- rows stay in the two-sided form h / dt <= C J q_dot (+ slack) <= inf that daqp takes, so
  nothing is negated; slack columns are +1 (rows are normalized) and the slack block of the
  Hessian and the slack bounds are constant;
- the objective Hessian is A^T A with A = [sqrt(2 W^2) J_tip; constant rows], one product;
- every buffer view is made once.

Rows are stacked in this order: fixed constraints, then the others (rows, slack variables and
`active` follow it). A constraint whose row count varies (anatomy boundaries) reserves
`row_count` rows and pads unused ones with an inactive row (0 q_dot >= -inf).
"""

from __future__ import annotations

import math
import time

import daqp
import numpy as np

from teleop.controller.constraints import Constraint
from teleop.controller.controller import ConstrainedController, ControlSolution, SolveStatus
from teleop.controller.objectives import JointMotion, TipTracking

_INFINITY = 1e30  # daqp's bound for "no bound"
_NO_ROWS = np.zeros(0, dtype=np.intp)
_NO_SLACK = np.zeros(0)


def _within(low: float, value: float, high: float) -> bool:
    return low <= value <= high


class CompiledCycle:
    def __init__(
        self, controller: ConstrainedController, objectives: list, constraints: list[Constraint]
    ) -> None:
        if controller.solver != "daqp":
            raise ValueError(
                "a compiled cycle solves with daqp; use ConstrainedController.step for other solvers"
            )
        self.controller, self.objectives = controller, list(objectives)
        state = controller.state
        if state.q.shape[0] != controller.model.nq or not np.any(state.jacobian):
            state.update(np.clip(np.zeros(controller.model.nq), controller.lower, controller.upper))
        n, dt = controller.model.nv, controller.dt
        fixed = [c for c in constraints if c.fixed() is not None]
        dynamic = [c for c in constraints if c.fixed() is None]
        self.constraints = fixed + dynamic
        counts = [c.row_count for c in self.constraints]
        offsets = np.cumsum([0, *counts]).tolist()
        rows, fixed_rows = offsets[-1], offsets[len(fixed)]
        soft_of_row = {
            r: c.soft
            for i, c in enumerate(self.constraints)
            if c.soft is not None
            for r in range(offsets[i], offsets[i + 1])
        }
        slack_rows = list(soft_of_row)
        size = n + len(slack_rows)
        self.n, self.rows, self.size, self.dt = n, rows, size, dt
        self._inverse_dt = 1.0 / dt

        # Constraint rows: C (rows, 6) and h (rows,); A = [C J | slack], lower = [lb; h / dt].
        self.coefficients = np.zeros((rows, 6))
        self.bound = np.zeros(rows)
        self.A = np.zeros((rows, size))
        # daqp's upper and lower bounds, [variables; rows], as the two rows of one array so
        # that the joint bounds are computed in place for both.
        self._bounds = np.array([np.full(size + rows, _INFINITY), np.full(size + rows, -_INFINITY)])
        self.upper, self.lower = self._bounds[0], self._bounds[1]
        for r, column in zip(slack_rows, range(n, size), strict=True):
            self.A[r, column] = 1.0
        self.lower[n:size] = 0.0
        self.upper[n:size] = [soft_of_row[r].slack_limit / dt for r in slack_rows]
        self._row_view, self._lower_rows = self.A[:, :n], self.lower[size:]

        if fixed:
            forms = [c.fixed() for c in fixed]
            self.coefficients[:fixed_rows] = np.vstack([f.coefficients for f in forms])
            self._fixed_offsets = np.concatenate([f.offsets for f in forms])
            self._fixed_gain = np.vstack([f.gain for f in forms])
        self._fixed_bound = self.bound[:fixed_rows]
        self._fixed_product = np.zeros(fixed_rows)
        self._has_fixed = bool(fixed)
        self._dynamic = [
            (
                c,
                self.coefficients[offsets[i] : offsets[i + 1]],
                self.bound[offsets[i] : offsets[i + 1]],
                c.variable_rows,
            )
            for i, c in enumerate(self.constraints)
            if i >= len(fixed)
        ]
        self._offsets = offsets
        self._any_variable = any(c.variable_rows for c in dynamic)
        self.row_labels: list[str | None] = [None] * rows
        for i, c in enumerate(self.constraints):
            if not c.variable_rows:
                self.row_labels[offsets[i] : offsets[i + 1]] = list(c.labels())
        self._slack_rows = slack_rows
        self._labels = tuple(self.row_labels)
        self._slack_labels = tuple(self.row_labels[r] for r in slack_rows)

        # Objective: P[:n, :n] = A_obj^T A_obj (+ generic terms), A_obj = [sqrt(2) W J_tip per
        # tracking objective; R, R^T R = the constant joint-motion Hessian]; c[:n] likewise.
        self.P = np.zeros((size, size))
        self.c = np.zeros(size)
        for r, column in zip(slack_rows, range(n, size), strict=True):
            self.P[column, column] = 2.0 * soft_of_row[r].cost
        tracking = [o for o in self.objectives if isinstance(o, TipTracking)]
        constant = np.zeros((n, n))
        for objective in self.objectives:
            if isinstance(objective, JointMotion):
                term = objective.term(state)
                constant += 2.0 * (term.matrix.T * term.weights**2) @ term.matrix
        self._generic = [o for o in self.objectives if not isinstance(o, (TipTracking, JointMotion))]
        # A constant PSD Hessian as R^T R (eigen-decomposition: it may be singular).
        values, vectors = np.linalg.eigh(constant)
        root = (vectors * np.sqrt(np.clip(values, 0.0, None))).T
        tracked = 6 * len(tracking)
        self._objective_rows = np.zeros((tracked + n, n))
        self._objective_rows[tracked:] = root
        root_weights = [np.sqrt(2.0) * o.term(state, np.zeros(6)).weights for o in tracking]
        self._tracking = [
            (
                self._objective_rows[6 * k : 6 * (k + 1)],
                self._objective_rows[6 * k : 6 * (k + 1)].T,
                weights[:, None],
                -weights / dt,
                np.zeros(6),
            )
            for k, weights in enumerate(root_weights)
        ]
        self._objective_rows_t = self._objective_rows.T
        self._hessian, self._gradient = self.P[:n, :n], self.c[:n]
        self._constant_hessian = constant

        # Joint bounds (ConstrainedController.joint_bounds), written into [upper; lower][:, :n].
        self._limits = np.vstack((controller.upper, controller.lower))
        self._limit_scale = controller.limit_gain / dt
        self._speed = controller.velocity_limit.copy()
        self._minus_speed = -self._speed
        self._joint_bounds = self._bounds[:, :n]
        # Where (limit - q) gain / dt is beyond the velocity limit on both sides, as floats.
        reach = controller.velocity_limit * dt / controller.limit_gain
        self._interior_low = (controller.lower + reach).tolist()
        self._interior_high = (controller.upper - reach).tolist()
        self._speed_bounds = np.vstack((self._speed, self._minus_speed))
        self._at_speed_limits = False
        self._settings = controller.solver_settings
        self.build_us = 0.0

    def assemble(self, q: np.ndarray, targets: dict) -> None:
        start = time.perf_counter()
        state = self.controller.state
        state.update(q)
        jacobian = state.jacobian
        multiply, matmul = np.multiply, np.matmul

        if self._has_fixed:
            matmul(self._fixed_gain, state.tip_position, out=self._fixed_product)
            np.subtract(self._fixed_offsets, self._fixed_product, out=self._fixed_bound)
        for constraint, coefficients, bound, variable in self._dynamic:
            k = constraint.write(state, coefficients, bound)
            if variable:
                coefficients[k:] = 0.0
                bound[k:] = -_INFINITY
        if self._any_variable:
            self._relabel()
        if self.rows:
            matmul(self.coefficients, jacobian, out=self._row_view)
            multiply(self.bound, self._inverse_dt, out=self._lower_rows)

        if self._tracking:
            desired = targets["tip"]
            gradient = self._gradient
            for index, (rows, rows_t, scale, target_scale, scaled_target) in enumerate(self._tracking):
                multiply(jacobian, scale, out=rows)
                multiply(desired, target_scale, out=scaled_target)
                if index == 0:
                    matmul(rows_t, scaled_target, out=gradient)
                else:
                    gradient += rows_t @ scaled_target
            matmul(self._objective_rows_t, self._objective_rows, out=self._hessian)
        else:
            self._hessian[:] = self._constant_hessian
            self._gradient[:] = 0.0
        for objective in self._generic:
            term = objective.term(state)
            weighted_t = term.matrix.T * (term.weights * term.weights)
            self._hessian += 2.0 * (weighted_t @ term.matrix)
            self._gradient -= (2.0 / self.dt) * (weighted_t @ term.target)

        # Far from every position limit the bounds are the velocity limits themselves: one
        # comparison in floats instead of four array operations.
        if all(map(_within, self._interior_low, q.tolist(), self._interior_high)):
            if not self._at_speed_limits:
                self._joint_bounds[:] = self._speed_bounds
                self._at_speed_limits = True
        else:
            bounds = self._joint_bounds
            np.subtract(self._limits, q, out=bounds)
            multiply(bounds, self._limit_scale, out=bounds)
            np.minimum(bounds, self._speed, out=bounds)
            np.maximum(bounds, self._minus_speed, out=bounds)
            self._at_speed_limits = False
        self.build_us = (time.perf_counter() - start) * 1e6

    def _relabel(self) -> None:
        for i, constraint in enumerate(self.constraints):
            if constraint.variable_rows:
                labels = constraint.labels()
                a, b = self._offsets[i], self._offsets[i + 1]
                self.row_labels[a:b] = [*labels, *[None] * (b - a - len(labels))]

    def step(self, q: np.ndarray, targets: dict) -> ControlSolution:
        """Assemble and solve; on failure the general controller's fall-backs take over."""
        self.assemble(q, targets)
        start = time.perf_counter()
        x, _, exitflag, info = daqp.solve(self.P, self.c, self.A, self.upper, self.lower, **self._settings)
        solve_us = (time.perf_counter() - start) * 1e6
        if exitflag < 1 or not math.isfinite(sum(x.tolist())):  # NaN and inf propagate
            return self.controller.step(q, self.objectives, targets, self.constraints)
        n, dt = self.n, self.dt
        q_dot = x[:n]
        labels = tuple(self.row_labels) if self._any_variable else self._labels
        return ControlSolution(
            q_dot * dt,
            q_dot,
            SolveStatus.OPTIMAL,
            self.build_us,
            solve_us,
            labels,
            info["lam"][self.size :].nonzero()[0] if self.rows else _NO_ROWS,
            tuple(map(labels.__getitem__, self._slack_rows)) if self._any_variable else self._slack_labels,
            x[n:] * dt if self._slack_rows else _NO_SLACK,
        )
