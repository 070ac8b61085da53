"""What every tissue surrogate is to the slave side: a force on the tool tip, per physics step,
and a state record the session traces under the tissue's own channel.

Tissues are computed in Python (PyBullet soft bodies fail at mm/mN scale: docs/references.md,
"PyBullet") and applied with `applyExternalForce`. Each implements `force_at` in floats, the slave side's
per-step call; `force_on_tool` is the same for numpy arrays (tests, scripts).
"""

from __future__ import annotations

from typing import ClassVar, NamedTuple

import numpy as np

Vec3 = tuple[float, float, float]


class Tissue:
    """A tissue surrogate. Subclasses set `channel` (the trace entity of `state()`) and `labels`
    (its fields, with units), and count their failures (a tear) in `faults`, described by
    `fault_text()`; `summary()` gives their figures for the session summary."""

    channel: ClassVar[str] = "tissue/state"
    labels: ClassVar[tuple[str, ...]] = ()
    faults: int = 0

    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        """World force (N) the tissue exerts on the tool tip at `tip` (m) moving at
        `tip_velocity` (m/s), advancing the tissue's state by `dt` (s)."""
        raise NotImplementedError

    def state(self) -> NamedTuple:
        """The tissue's state after the last step, a named record in the order of `labels`."""
        raise NotImplementedError

    def fault_text(self) -> str:
        """What the last failure was (called when `faults` has grown)."""
        return "tissue failed"

    def summary(self) -> dict[str, float]:
        return {}

    def force_on_tool(self, tip: np.ndarray, tip_velocity: np.ndarray, dt: float) -> np.ndarray:
        """`force_at` for arrays: the force (3,) in N."""
        return np.array(self.force_at(tuple(tip.tolist()), tuple(np.asarray(tip_velocity).tolist()), dt))
