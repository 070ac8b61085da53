"""Constraints on a tool frame other than the tip, and constraint sets switched by a task's
phase (seed slides 62-66: the suturing fixtures act on the needle's point and centre).

`OnToolPoint` moves a fixed-form constraint (`FixedForm`: rows C [dp; dtheta] >= h0 - K p) from
the tip to the tool-fixed point p = p_tip + R o (o in the tip frame, m): that point moves with
the tip twist as dp_tip - [R o]x dtheta (`CycleState`), so the rows on the tip twist are
[C_v, C_w - C_v [R o]x] >= h0 - K p, renormalized each cycle (constraints.base). It writes every
cycle (not a fixed form), so the sessions with tip fixtures alone keep their fixed rows.

`PhaseConstraints` holds every phase's constraints, built once; `select(i)` switches the rows
written from the next cycle on (a switch allocates nothing). Its row count is the largest
phase's; the others pad (`variable_rows`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from core.so3 import skew
from teleop.controller.constraints.base import Constraint, FixedRows
from teleop.controller.state import CycleState


class OnToolPoint(Constraint):
    """`constraint` (one with a `fixed()` form, no zero row) applied to the tool point `offset`
    (m, tip frame) instead of the tip; `frame` names that point in its labels."""

    def __init__(self, constraint: Constraint, offset: np.ndarray, frame: str) -> None:
        form = constraint.fixed()
        if form is None:
            raise ValueError(f"constraint {constraint.name!r}: OnToolPoint needs a fixed-form constraint")
        if not np.all(np.einsum("ij,ij->i", form.coefficients, form.coefficients) > 0.0):
            raise ValueError(f"constraint {constraint.name!r}: OnToolPoint needs rows that are not zero")
        self.name, self.soft, self.frame = f"{constraint.name}@{frame}", constraint.soft, frame
        self.offset = np.asarray(offset, dtype=float)
        self.constraint, self._form = constraint, form  # the wrapped one: its point, its line
        self._labels = tuple(f"{label}@{frame}" for label in constraint.labels())
        k = len(self._labels)
        # The cycle's buffers, made once: a row [C_v, C_w - C_v [R o]x] has norm >= |C_v| or
        # |C_w| (unit), so no row is zero and none needs a mask.
        self._linear, self._angular = form.coefficients[:, :3], form.coefficients[:, 3:]
        self._arm, self._point, self._gained = np.zeros(3), np.zeros(3), np.zeros(k)
        self._skew, self._moment = np.zeros((3, 3)), np.zeros((k, 3))
        self._squares, self._norms = np.zeros((k, 6)), np.zeros(k)
        self._norms_column = self._norms[:, None]

    def labels(self) -> tuple[str, ...]:
        return self._labels

    def point(self, state: CycleState) -> np.ndarray:
        """The frame's world position (m) this cycle."""
        return state.tip_position + state.tip_rotation @ self.offset

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        arm, skew_arm, matmul = self._arm, self._skew, np.matmul
        matmul(state.tip_rotation, self.offset, out=arm)
        x, y, z = arm.tolist()
        skew_arm[0, 1], skew_arm[0, 2], skew_arm[1, 2] = -z, y, -x
        skew_arm[1, 0], skew_arm[2, 0], skew_arm[2, 1] = z, -y, x
        coefficients[:, :3] = self._linear
        matmul(self._linear, skew_arm, out=self._moment)
        np.subtract(self._angular, self._moment, out=coefficients[:, 3:])
        np.add(state.tip_position, arm, out=self._point)
        matmul(self._form.gain, self._point, out=self._gained)
        np.subtract(self._form.offsets, self._gained, out=bound)
        norms = self._norms
        np.multiply(coefficients, coefficients, out=self._squares)
        np.sum(self._squares, axis=1, out=norms)
        np.sqrt(norms, out=norms)
        coefficients /= self._norms_column
        bound /= norms
        return len(self._labels)

    def reference_write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        """The readable form of `write` (what the tests check it against): the rows
        [C_v, C_w - C_v [R o]x] >= h0 - K (p_tip + R o), normalized."""
        arm = state.tip_rotation @ self.offset
        form = self._form
        linear = form.coefficients[:, :3]
        coefficients[:, :3] = linear
        np.subtract(form.coefficients[:, 3:], linear @ skew(arm), out=coefficients[:, 3:])
        np.subtract(form.offsets, form.gain @ (state.tip_position + arm), out=bound)
        norms = np.sqrt(np.einsum("ij,ij->i", coefficients, coefficients))
        coefficients /= norms[:, None]
        bound /= norms
        return len(self._labels)


class HoldOrientation(FixedRows):
    """The tool's rotation held: each world component of the angular motion within
    `tolerance` rad per cycle (slide 62's rotation fixtures with no free axis)."""

    def __init__(self, name: str, tolerance: float) -> None:
        if not tolerance > 0.0:
            raise ValueError(f"{name}: tolerance {tolerance!r} rad per cycle: expected > 0")
        self.name, self.tolerance = name, tolerance
        rotation = np.hstack((np.zeros((3, 3)), np.eye(3)))
        coefficients = np.vstack((rotation, -rotation))
        labels = [f"{name}[{a}>=]" for a in "xyz"] + [f"{name}[{a}<=]" for a in "xyz"]
        self._fix(coefficients, np.full(6, -tolerance), np.zeros((6, 3)), labels)


class PhaseConstraints(Constraint):
    """The constraint sets of a task's phases (`phases[i]`: the constraints of phase i, none of
    them soft), one active at a time (`index`)."""

    variable_rows = True

    def __init__(self, name: str, phases: Sequence[Sequence[Constraint]]) -> None:
        self.name, self.index = name, 0
        self.phases = tuple(tuple(phase) for phase in phases)
        if not self.phases:
            raise ValueError(f"{name}: expected at least one phase")
        for phase in self.phases:
            for c in phase:
                if c.soft is not None or c.variable_rows:
                    raise ValueError(f"{name}: constraint {c.name!r} must be hard with fixed rows")
        self._row_count = max(sum(c.row_count for c in phase) for phase in self.phases)
        self._labels = tuple(tuple(label for c in phase for label in c.labels()) for phase in self.phases)
        # Each phase's (constraint, first row, last row): slices cut once per write.
        self._spans = []
        for phase in self.phases:
            offsets = np.cumsum([0, *(c.row_count for c in phase)]).tolist()
            self._spans.append(tuple((c, offsets[i], offsets[i + 1]) for i, c in enumerate(phase)))

    @property
    def row_count(self) -> int:
        return self._row_count

    def select(self, index: int) -> None:
        """Phase `index`'s constraints from the next cycle on."""
        if not 0 <= index < len(self.phases):
            raise ValueError(f"{self.name}: phase {index} of {len(self.phases)}")
        self.index = index

    def labels(self) -> tuple[str, ...]:
        return self._labels[self.index]

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        end = 0
        for constraint, start, end in self._spans[self.index]:
            constraint.write(state, coefficients[start:end], bound[start:end])
        return end
