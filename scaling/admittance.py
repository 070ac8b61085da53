"""Cooperative admittance and uForce scaling (seed slide 91)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaling.params import check_number


@dataclass(frozen=True)
class AdmittanceParams:
    """x_dot = alpha (F_h - gamma F_t), and omega = alpha_rotation (tau_h - gamma_rotation tau_t).

    alpha in m/(s N), alpha_rotation in rad/(s N m), gamma and gamma_rotation dimensionless
    (the seed's example gamma = 500: 2 mN at the tip weighs like 1 N at the handle).
    """

    alpha: float = 0.005
    alpha_rotation: float = 0.2
    gamma: float = 500.0
    gamma_rotation: float = 500.0

    def __post_init__(self) -> None:
        check_number(self.alpha, "alpha", positive=True)
        check_number(self.alpha_rotation, "alpha_rotation", minimum=0.0)
        check_number(self.gamma, "gamma", minimum=0.0)
        check_number(self.gamma_rotation, "gamma_rotation", minimum=0.0)


def cooperative_velocity(handle_force: np.ndarray, alpha: float) -> np.ndarray:
    """Slide 91, cooperative control: x_dot = alpha F_h (m/s)."""
    return alpha * np.asarray(handle_force, dtype=float)


def uforce_velocity(
    handle_force: np.ndarray, tip_force: np.ndarray, alpha: float, gamma: float
) -> np.ndarray:
    """Slide 91, uForce scaling: x_dot = alpha (F_h - gamma F_t) (m/s)."""
    return alpha * (np.asarray(handle_force, dtype=float) - gamma * np.asarray(tip_force, dtype=float))


def uforce_twist(handle_wrench: np.ndarray, tip_wrench: np.ndarray, params: AdmittanceParams) -> np.ndarray:
    """The 6-DOF form: [v; omega] from [F_h; tau_h] and [F_t; tau_t] with separate gains."""
    handle = np.asarray(handle_wrench, dtype=float)
    tip = np.asarray(tip_wrench, dtype=float)
    return np.concatenate(
        (
            uforce_velocity(handle[:3], tip[:3], params.alpha, params.gamma),
            uforce_velocity(handle[3:], tip[3:], params.alpha_rotation, params.gamma_rotation),
        )
    )
