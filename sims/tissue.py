"""What every tissue surrogate is to the slave side: a force on the tool tip, per physics step.

Tissues are computed in Python (PyBullet soft bodies fail at mm/mN scale: docs/references.md, "PyBullet") and
applied with `applyExternalForce`. Each implements `force_at` in floats, the slave side's
per-step call; `force_on_tool` is the same for numpy arrays (tests, scripts).
"""

from __future__ import annotations

import numpy as np

Vec3 = tuple[float, float, float]


class Tissue:
    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        """World force (N) the tissue exerts on the tool tip at `tip` (m) moving at
        `tip_velocity` (m/s), advancing the tissue's state by `dt` (s)."""
        raise NotImplementedError

    def force_on_tool(self, tip: np.ndarray, tip_velocity: np.ndarray, dt: float) -> np.ndarray:
        """`force_at` for arrays: the force (3,) in N."""
        return np.array(self.force_at(tuple(tip.tolist()), tuple(np.asarray(tip_velocity).tolist()), dt))
