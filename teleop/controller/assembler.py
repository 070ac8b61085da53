"""The controller's QP (see `controller`), assembled each cycle into preallocated buffers: the
one assembler, for every solver. The list-stacking build it replaced is the reference oracle
of the tests (tests/qp_reference.py), which check that both give the same problem and solution.

What makes the cycle cheap (about 1 us per numpy call on a small array, so calls are counted):

- every constraint row is coefficients C (6 per row, on the tip twist) times the tip Jacobian:
  constraints write C and h, and one product C @ J_tip gives all rows;
- fixed rows (`Constraint.fixed()`: world half-spaces, polyhedra, point/line/plane fixtures) have
  constant C, written once here, and h / dt = (h0 - K p_tip) / dt for all of them in one product;
- rows stay in the two-sided form h / dt <= C J q_dot (+ slack) <= inf that daqp takes, so
  nothing is negated; slack columns are +1 (rows are normalized) and the slack block of the
  Hessian and the slack bounds are constant;
- objectives declare what is constant (`Objective.precompute`): the Hessian is A^T A with
  A = [sqrt(2) W J_tip per tip-tracking objective; R, R^T R = the constant Hessians], one
  product;
- every buffer view is made once;
- products go through np.dot where the output buffer is contiguous: the same BLAS call as
  np.matmul (the same bits, tests/test_reference_traces.py) at half numpy's overhead.

Rows are stacked in this order: fixed constraints, then the others (rows, slack variables and
`active` follow it). A constraint whose row count varies (anatomy boundaries) reserves
`row_count` rows and pads unused ones with an inactive row (0 q_dot >= -inf).

The relaxed problem (every hard row made soft at RELAXED_COST, for the controller's fall-back)
has buffers of its own, filled from the cycle's by `relax()` only when a solve fails.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from teleop.controller.constraints import Constraint, Softness
from teleop.controller.limits import JointBounds
from teleop.controller.objectives import ConstantHessian, Objective, Targets, TipRows
from teleop.controller.state import CycleState

INFINITY = 1e30  # daqp's bound for "no bound"
RELAXED_COST = 1e9  # per (row unit)^2: steeper than any configured soft layer
RELAXED = Softness(RELAXED_COST, np.inf)


def _product(out: np.ndarray):
    """np.dot where it may write `out` (C-contiguous: no slack columns beside it), else
    np.matmul (which takes any view): both the same BLAS product."""
    return np.dot if out.flags.c_contiguous else np.matmul


class QpBuffers:
    """One QP in daqp's form: 1/2 x^T P x + c^T x, lower <= [x; A x] <= upper, with
    x = [q_dot (n); slack / dt (one per slack row)]. The slack parts are written here, once.
    `G`, `h` (G x <= h, the rows negated) are filled only for solvers other than daqp."""

    def __init__(self, n: int, rows: int, slacks: Sequence[tuple[int, Softness]], dt: float) -> None:
        size = n + len(slacks)
        self.n, self.rows, self.size = n, rows, size
        self.slack_rows = [r for r, _ in slacks]
        self.P = np.zeros((size, size))
        self.c = np.zeros(size)
        self.A = np.zeros((rows, size))
        # [upper; lower] of [variables; rows] as the two rows of one array, so that the joint
        # bounds are computed in place for both.
        self.bounds = np.array([np.full(size + rows, INFINITY), np.full(size + rows, -INFINITY)])
        self.upper, self.lower = self.bounds[0], self.bounds[1]
        for column, (r, softness) in enumerate(slacks, start=n):
            self.P[column, column] = 2.0 * softness.cost
            self.A[r, column] = 1.0
            self.upper[column] = softness.slack_limit / dt
        self.lower[n:size] = 0.0
        self.G = np.zeros((rows, size))
        self.h = np.zeros(rows)


class Assembler:
    """The QP of fixed objectives and constraints at each cycle's q, into `qp` (and, after a
    failed solve, `relaxed`)."""

    def __init__(
        self,
        state: CycleState,
        objectives: Sequence[Objective],
        constraints: Sequence[Constraint],
        dt: float,
        limit_gain: float,
    ) -> None:
        """`limit_gain`: the share of the distance to a joint position limit one cycle may
        cover (see `limits.JointBounds`)."""
        self.state, self.objectives, self.dt = state, tuple(objectives), dt
        fixed = [c for c in constraints if c.fixed() is not None]
        self.constraints = (*fixed, *(c for c in constraints if c.fixed() is None))
        self.n = state.model.nv
        self._layout_rows(len(fixed))
        self._layout_objective()
        # The joint bounds (slide 86), written into [upper; lower][:, :n] of the QP.
        self.joint_bounds = JointBounds(state.model, dt, limit_gain, self.qp.bounds[:, : self.n])
        self.build_us = 0.0

    def _layout_rows(self, fixed_count: int) -> None:
        n, dt, constraints = self.n, self.dt, self.constraints
        offsets = np.cumsum([0, *(c.row_count for c in constraints)]).tolist()
        self.rows = rows = offsets[-1]
        fixed_rows = offsets[fixed_count]
        softness = [c.soft for c in constraints for _ in range(c.row_count)]
        self.qp = QpBuffers(n, rows, [(r, s) for r, s in enumerate(softness) if s is not None], dt)
        self.relaxed = QpBuffers(n, rows, [(r, s or RELAXED) for r, s in enumerate(softness)], dt)
        self._inverse_dt = 1.0 / dt
        # Constraint rows: C (rows, 6) and h (rows,); A = [C J | slack], lower = [lb; h / dt].
        self.coefficients = np.zeros((rows, 6))
        self.bound = np.zeros(rows)
        self._row_view = self.qp.A[:, :n]
        self._rows_product = _product(self._row_view)
        if fixed_count:
            # h / dt = [-K, h0] [p_tip; 1] / dt: the fixed rows' lower bounds in one product
            # with the tip pose's last column.
            forms = [c.fixed() for c in constraints[:fixed_count]]
            self.coefficients[:fixed_rows] = np.vstack([f.coefficients for f in forms])
            offsets_column = np.concatenate([f.offsets for f in forms])[:, None]
            self._fixed_affine = np.hstack((-np.vstack([f.gain for f in forms]), offsets_column)) / dt
        self._fixed_lower = self.qp.lower[self.qp.size : self.qp.size + fixed_rows]
        self._dynamic_bound = self.bound[fixed_rows:]
        self._dynamic_lower = self.qp.lower[self.qp.size + fixed_rows :]
        self._has_fixed, self._has_dynamic = bool(fixed_count), rows > fixed_rows
        self._dynamic = [
            (c, self.coefficients[offsets[i] : offsets[i + 1]], self.bound[offsets[i] : offsets[i + 1]])
            for i, c in enumerate(constraints)
            if i >= fixed_count
        ]
        self._variable = [
            (c, offsets[i], offsets[i + 1]) for i, c in enumerate(constraints) if c.variable_rows
        ]
        self.row_labels: list[str | None] = [None] * rows
        for i, c in enumerate(constraints):
            if not c.variable_rows:
                self.row_labels[offsets[i] : offsets[i + 1]] = list(c.labels())
        self._labels = tuple(self.row_labels)
        self._slack_labels = tuple(self.row_labels[r] for r in self.qp.slack_rows)

    def _layout_objective(self) -> None:
        # P[:n, :n] = A_obj^T A_obj (+ the terms built each cycle), A_obj = [sqrt(2) W J_tip per
        # tip-tracking objective; R, R^T R = the sum of the constant Hessians]; c[:n] likewise.
        n, dt = self.n, self.dt
        forms = [(o, o.precompute(n)) for o in self.objectives]
        tracking = [form.weights for _, form in forms if isinstance(form, TipRows)]
        constant = np.zeros((n, n))
        self._moving = []  # (objective, -(2 / dt) A^T W^2): constant Hessian, b from term()
        for objective, form in forms:
            if isinstance(form, ConstantHessian):
                weighted_t = form.matrix.T * form.weights**2
                constant += 2.0 * weighted_t @ form.matrix
                if form.moving_target:
                    self._moving.append((objective, (-2.0 / dt) * weighted_t))
        self._generic = [o for o, form in forms if form is None]
        # A constant PSD Hessian as R^T R (eigen-decomposition: it may be singular).
        values, vectors = np.linalg.eigh(constant)
        root = (vectors * np.sqrt(np.clip(values, 0.0, None))).T
        tracked = 6 * len(tracking)
        self._objective_rows = np.zeros((tracked + n, n))
        self._objective_rows[tracked:] = root
        self._tracking = []
        for k, weights in enumerate(tracking):
            rows = self._objective_rows[6 * k : 6 * (k + 1)]
            root_weights = np.sqrt(2.0) * weights
            self._tracking.append((rows, rows.T, root_weights[:, None], -root_weights / dt, np.zeros(6)))
        self._objective_rows_t = self._objective_rows.T
        self._hessian, self._gradient = self.qp.P[:n, :n], self.qp.c[:n]
        self._hessian_product = _product(self._hessian)
        self._constant_hessian = constant

    def assemble(self, q: np.ndarray, targets: Targets) -> None:
        """The cycle's QP at q into `qp`."""
        start = time.perf_counter()
        state = self.state
        state.update(q)
        self._constraint_rows(state)
        self._objective(state, targets)
        self.joint_bounds.write(q)
        self.build_us = (time.perf_counter() - start) * 1e6

    def _constraint_rows(self, state: CycleState) -> None:
        if self._has_fixed:
            np.dot(self._fixed_affine, state.tip_pose[:, 3], out=self._fixed_lower)
        for constraint, coefficients, bound in self._dynamic:
            k = constraint.write(state, coefficients, bound)
            if constraint.variable_rows:
                coefficients[k:] = 0.0
                bound[k:] = -INFINITY
        if self._variable:
            for constraint, a, b in self._variable:
                labels = constraint.labels()
                self.row_labels[a:b] = [*labels, *[None] * (b - a - len(labels))]
        if self.rows:
            self._rows_product(self.coefficients, state.jacobian, out=self._row_view)
        if self._has_dynamic:
            np.multiply(self._dynamic_bound, self._inverse_dt, out=self._dynamic_lower)

    def _objective(self, state: CycleState, targets: Targets) -> None:
        jacobian, gradient, multiply = state.jacobian, self._gradient, np.multiply
        if self._tracking:
            desired = targets.tip
            for index, (rows, rows_t, scale, target_scale, scaled_target) in enumerate(self._tracking):
                multiply(jacobian, scale, out=rows)
                multiply(desired, target_scale, out=scaled_target)
                if index == 0:
                    np.dot(rows_t, scaled_target, out=gradient)
                else:
                    gradient += rows_t @ scaled_target
            self._hessian_product(self._objective_rows_t, self._objective_rows, out=self._hessian)
        else:
            self._hessian[:] = self._constant_hessian
            gradient[:] = 0.0
        for objective, scaled_t in self._moving:
            gradient += scaled_t.dot(objective.term(state, targets).target)
        for objective in self._generic:
            term = objective.term(state, targets)
            weighted_t = term.matrix.T * (term.weights * term.weights)
            self._hessian += 2.0 * weighted_t.dot(term.matrix)
            gradient -= (2.0 / self.dt) * weighted_t.dot(term.target)

    def relax(self) -> None:
        """The relaxed problem of this cycle into `relaxed`: the same rows, objective and
        bounds, a slack on every row (the hard ones at RELAXED_COST, unbounded)."""
        start = time.perf_counter()
        n, qp, relaxed = self.n, self.qp, self.relaxed
        relaxed.P[:n, :n] = qp.P[:n, :n]
        relaxed.c[:n] = qp.c[:n]
        relaxed.A[:, :n] = qp.A[:, :n]
        relaxed.bounds[:, :n] = qp.bounds[:, :n]
        relaxed.lower[relaxed.size :] = qp.lower[qp.size :]
        self.build_us += (time.perf_counter() - start) * 1e6

    def labels(self) -> tuple[str | None, ...]:
        """Row labels of this cycle (None: a padding row)."""
        return tuple(self.row_labels) if self._variable else self._labels

    def slack_labels(self, buffers: QpBuffers) -> tuple[str | None, ...]:
        if buffers is self.qp and not self._variable:
            return self._slack_labels
        return tuple(map(self.row_labels.__getitem__, buffers.slack_rows))
