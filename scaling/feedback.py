"""Teleoperation force feedback: the tip force scaled to the master, saturated by norm."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.checks import bounded, check_bounds
from scaling.errors import ScalingError


@dataclass(frozen=True)
class FeedbackParams:
    """F_m = -gamma R_master_slave F_t, saturated at `max_force` (N), the device's peak."""

    gamma: float = bounded(500.0, low=0.0)
    max_force: float = bounded(3.3, low=0.0, strict=True, unit="N")

    def __post_init__(self) -> None:
        check_bounds(self, "", error=ScalingError)


def saturation_scale(fx: float, fy: float, fz: float, max_norm: float) -> float:
    """Factor in (0, 1] that brings the vector's norm to at most `max_norm`."""
    norm = (fx * fx + fy * fy + fz * fz) ** 0.5
    return max_norm / norm if norm > max_norm else 1.0


def saturate_norm(force: np.ndarray, max_norm: float) -> np.ndarray:
    """Scale `force` down to `max_norm` if it is longer, keeping its direction.

    Per-axis clipping would turn the force toward the box's corner: the operator would be pushed
    in a direction the tissue never pushed.
    """
    vector = np.asarray(force, dtype=float)
    return vector * saturation_scale(*vector.tolist(), max_norm)


def teleop_feedback_force(
    tip_force_in_slave: np.ndarray, master_R_slave: np.ndarray, params: FeedbackParams
) -> np.ndarray:
    """F_m = -gamma R_master_slave F_t, norm-saturated at params.max_force (N, master frame).

    The operator feels the tissue's reaction: the tool pushes +F_t on the tissue, the hand is
    pushed back along -F_t, magnified by gamma.
    """
    force = -params.gamma * (
        np.asarray(master_R_slave, dtype=float) @ np.asarray(tip_force_in_slave, dtype=float)
    )
    return saturate_norm(force, params.max_force)
