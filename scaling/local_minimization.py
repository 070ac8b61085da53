"""Local force minimization (seed slides 93, 96-97): yield sideways toward least resistance.

The tip force is split along the operator's intended direction u = F_h / ||F_h|| and across it:
F_t = F_par + F_lat, F_par = (F_t . u) u. The lateral part is magnified:

    x_dot = alpha (F_h - gamma F_par - gamma_eff F_lat),  gamma_eff = gamma + s (gamma_lateral - gamma)

so the tool gives way sideways, away from where the tissue pushes back hardest, which is toward
the direction of least resistance. s in [0, 1] is the sensitivity: 0 is plain uForce scaling
(gamma_eff = gamma), 1 the full lateral gain; the operator overrides it by pushing harder across
(the lateral term is a force-scale, so a larger F_h component wins). No intent (F_h = 0): no
direction to be lateral to, plain uForce.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.checks import bounded
from scaling.errors import ScalingError
from scaling.params import check_number

_NO_INTENT = 1e-12


@dataclass(frozen=True)
class LateralParams:
    gamma_lateral: float = bounded(5000.0, low=0.0)
    sensitivity: float = bounded(0.0, low=0.0, high=1.0)

    def __post_init__(self) -> None:
        check_number(self.gamma_lateral, "gamma_lateral", minimum=0.0)
        check_number(self.sensitivity, "sensitivity", minimum=0.0)
        if self.sensitivity > 1.0:
            raise ScalingError(f"sensitivity: expected a number in [0, 1], got {self.sensitivity}")


def lateral_velocity(
    hx: float,
    hy: float,
    hz: float,
    tx: float,
    ty: float,
    tz: float,
    alpha: float,
    gamma: float,
    gamma_eff: float,
) -> tuple[float, float, float]:
    """Scalar kernel of the law above, for handle force h and tip force t."""
    norm = (hx * hx + hy * hy + hz * hz) ** 0.5
    if norm <= _NO_INTENT or gamma_eff == gamma:
        return alpha * (hx - gamma * tx), alpha * (hy - gamma * ty), alpha * (hz - gamma * tz)
    ux, uy, uz = hx / norm, hy / norm, hz / norm
    along = tx * ux + ty * uy + tz * uz
    px, py, pz = along * ux, along * uy, along * uz
    return (
        alpha * (hx - gamma * px - gamma_eff * (tx - px)),
        alpha * (hy - gamma * py - gamma_eff * (ty - py)),
        alpha * (hz - gamma * pz - gamma_eff * (tz - pz)),
    )


def effective_lateral_gain(gamma: float, params: LateralParams) -> float:
    return gamma + params.sensitivity * (params.gamma_lateral - gamma)


def local_minimization_velocity(
    handle_force: np.ndarray, tip_force: np.ndarray, alpha: float, gamma: float, params: LateralParams
) -> np.ndarray:
    """x_dot (m/s) by the law in the module docstring."""
    h = np.asarray(handle_force, dtype=float).tolist()
    t = np.asarray(tip_force, dtype=float).tolist()
    return np.array(lateral_velocity(*h, *t, alpha, gamma, effective_lateral_gain(gamma, params)))
