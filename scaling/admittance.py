"""Cooperative admittance and uForce scaling (seed slide 91)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.checks import bounded, check_bounds
from scaling.errors import ScalingError


@dataclass(frozen=True)
class AdmittanceParams:
    """x_dot = alpha (F_h - gamma F_t) (slide 91): alpha in m/(s N), gamma dimensionless (the
    seed's example gamma = 500: 2 mN at the tip weighs like 1 N at the handle).

    Translation only: the handle and tip sensors measure force, not torque, and the scripted
    hand applies none, so a rotational admittance would have nothing to act on. The tool keeps
    its orientation (the controller's orientation objective holds it).
    """

    alpha: float = bounded(0.005, low=0.0, strict=True, unit="m/(s N)")
    gamma: float = bounded(500.0, low=0.0)

    def __post_init__(self) -> None:
        check_bounds(self, "", error=ScalingError)


def cooperative_velocity(handle_force: np.ndarray, alpha: float) -> np.ndarray:
    """Slide 91, cooperative control: x_dot = alpha F_h (m/s)."""
    return alpha * np.asarray(handle_force, dtype=float)


def uforce_velocity(
    handle_force: np.ndarray, tip_force: np.ndarray, alpha: float, gamma: float
) -> np.ndarray:
    """Slide 91, uForce scaling: x_dot = alpha (F_h - gamma F_t) (m/s)."""
    return alpha * (np.asarray(handle_force, dtype=float) - gamma * np.asarray(tip_force, dtype=float))
