"""The base of every constraint: the seed's form H J dq >= h (slides 56, 62-65, 74, 86, 89), as
rows per cycle.

Every constraint here acts on points of the tool or on its rotation, so its rows are
coefficients C (k, 6) on the tip twist [dp; dtheta] (world-aligned at the tip) times the tip
Jacobian: H J = C J_tip. A constraint writes C and h; the controller multiplies by J_tip once
for all of them.

Rows are written normalized: each coefficient row has unit norm (a zero row stays zero), so its
bound is a distance in m (or an angle in rad) along a unit direction of tip motion, whatever the
constraint's natural units (the tip-direction row is m^2 in the seed). A solver's absolute
tolerance then means the same on every row, and a soft row's slack is in m.

Hard rows must hold; soft rows get a slack s >= 0 (slides 69-70): H J dq + s >= h,
0 <= s <= s_up, cost eta s^2.

Two kinds:
- fixed rows (`fixed()` gives their `FixedForm`): C constant and h = h0 - K p_tip with K (k, 3)
  constant: half-spaces fixed in the world (planes on the tip, polyhedra, point/line/plane
  fixtures) and constant rows. The assembler evaluates all of them in one product.
- the others write C and h each cycle (`write`): shaft points, the RCM, other slaves, meshes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from teleop.controller.state import CycleState


@dataclass(frozen=True)
class Rows:
    matrix: np.ndarray  # (k, n): H J, on dq
    bound: np.ndarray  # (k,): h
    labels: tuple[str, ...]
    coefficients: np.ndarray  # (k, 6): H, on the tip twist; unit rows


@dataclass(frozen=True)
class Softness:
    """How a soft constraint yields: slack cost eta (per m of the normalized row, squared) and
    bound (m)."""

    cost: float
    slack_limit: float


@dataclass(frozen=True)
class FixedForm:
    """Rows C [dp; dtheta] >= h0 - K p_tip with constant, normalized C (k, 6), h0 (k,), K (k, 3)."""

    coefficients: np.ndarray
    offsets: np.ndarray
    gain: np.ndarray

    @staticmethod
    def normalized(coefficients, offsets, gain) -> FixedForm:
        coefficients, offsets = np.array(coefficients, dtype=float), np.array(offsets, dtype=float)
        norms = np.sqrt(np.einsum("ij,ij->i", coefficients, coefficients))
        norms[norms == 0.0] = 1.0
        return FixedForm(
            coefficients / norms[:, None], offsets / norms, np.array(gain, dtype=float) / norms[:, None]
        )

    def write(self, tip_position: np.ndarray, coefficients: np.ndarray, bound: np.ndarray) -> int:
        coefficients[:] = self.coefficients
        np.subtract(self.offsets, self.gain.dot(tip_position), out=bound)  # dot: @'s bits, faster
        return len(self.offsets)


class Constraint:
    """`row_count` rows at most; `write` fills the first k of them and returns k (the number
    of rows may vary per cycle only for constraints that say so with `variable_rows`).

    `write` gets the same buffer views every cycle, zeroed before the first call, so columns
    that are zero for good (a point constraint's rotation part) need not be rewritten."""

    name: str
    soft: Softness | None = None
    variable_rows = False
    # Whether `clearance` (m) measures the tool's distance to a boundary (anatomy meshes).
    measures_clearance = False
    clearance = math.nan

    @property
    def row_count(self) -> int:
        return len(self.labels())

    def labels(self) -> tuple[str, ...]:
        """Labels of the rows written by the last `write` (all of them for fixed counts)."""
        raise NotImplementedError

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        raise NotImplementedError

    def path(self) -> np.ndarray | None:
        """The curve (N, 3), world, m, that this constraint guides the tip along (the path of a
        path-tracing task, against which the session measures the tip's error), or None."""
        return None

    def fixed(self) -> FixedForm | None:
        """The constant form of the rows, when they have one (the assembler then evaluates
        them together with the other fixed rows)."""
        return None

    def rows(self, state: CycleState) -> Rows:
        coefficients, bound = np.zeros((self.row_count, 6)), np.zeros(self.row_count)
        k = self.write(state, coefficients, bound)
        return Rows(coefficients[:k] @ state.jacobian, bound[:k], self.labels()[:k], coefficients[:k])


class FixedRows(Constraint):
    """A constraint whose rows are a `FixedForm`, set by `_fix(C, h0, K, labels)` in the
    subclass's `__post_init__`."""

    def _fix(self, coefficients, offsets, gain, labels) -> None:
        object.__setattr__(self, "_fixed", FixedForm.normalized(coefficients, offsets, gain))
        object.__setattr__(self, "_labels", tuple(labels))

    def fixed(self) -> FixedForm:
        return self._fixed

    def labels(self) -> tuple[str, ...]:
        return self._labels

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        return self._fixed.write(state.tip_position, coefficients, bound)
