"""Global tip-force limiting with a virtual spring (seed slide 93).

f_lim = f_max |f_h| / ||f_h||                      (per axis: the user's force distributes the limit)
x_dot_lim = x_dot (f_lim - |f_t|) / f_spring      (virtual spring)

Interpretation implemented here, axis by axis in the frame of F_h and F_t (world):
- x_dot is the velocity the admittance law commands (slide 91, uForce included).
- A component LOADS the tip when it moves along the tip force on that axis (x_dot_i F_t,i > 0) or
  the axis carries no tip force yet (F_t,i = 0: any motion may start loading it). A component that
  UNLOADS the tip (x_dot_i F_t,i < 0) is passed unchanged: backing out is never slowed.
- A loading component is multiplied by s_i = clip((f_lim,i - |F_t,i|) / f_spring, -1, 1): 1 far
  below the limit (no gain above the operator's command), falling linearly to 0 as |F_t,i|
  reaches f_lim,i, negative above it, where the tool backs off, at most as fast as commanded.
- ||f_lim|| = f_max, so holding every axis within its share holds the norm within f_max.
- ||f_h|| = 0 (no intent): the limit is spread evenly, f_max / sqrt(3) per axis.
The other axes keep moving while one sits at its limit: motion continues along the boundary.
A component whose share of the intent is below f_spring / f_max is slowed even in free space;
keep f_spring well below f_max (default f_max / 5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaling.errors import ScalingError
from scaling.params import check_number

_EVEN_SHARE = 1.0 / 3.0**0.5
_NO_INTENT = 1e-12  # N: below this the handle force has no direction


@dataclass(frozen=True)
class LimitParams:
    """f_max: the task's tip-force limit (N); f_spring: the virtual spring's force span (N)."""

    f_max: float = 0.0075
    f_spring: float = 0.0015

    def __post_init__(self) -> None:
        check_number(self.f_max, "f_max", positive=True)
        check_number(self.f_spring, "f_spring", positive=True)
        if self.f_spring > self.f_max:
            raise ScalingError(f"f_spring: expected at most f_max = {self.f_max}, got {self.f_spring}")


def distribute(ix: float, iy: float, iz: float, f_max: float) -> tuple[float, float, float]:
    """Per-axis limits f_max |i| / ||i|| for an intent vector i (scalar kernel)."""
    norm = (ix * ix + iy * iy + iz * iz) ** 0.5
    if norm <= _NO_INTENT:
        share = f_max * _EVEN_SHARE
        return share, share, share
    scale = f_max / norm
    return abs(ix) * scale, abs(iy) * scale, abs(iz) * scale


def limit_axis(velocity: float, tip_force: float, limit: float, f_spring: float) -> tuple[float, float]:
    """One axis of the virtual-spring law: (limited velocity, factor applied)."""
    # Signs compared, not multiplied: the product of two tiny values underflows to 0 and would
    # turn an unloading component into a loading one (hypothesis found 4e-165 m/s x 4e-163 N).
    if (velocity < 0.0 < tip_force) or (tip_force < 0.0 < velocity):
        return velocity, 1.0
    factor = (limit - abs(tip_force)) / f_spring
    if factor > 1.0:
        factor = 1.0
    elif factor < -1.0:
        factor = -1.0
    return velocity * factor, factor


def limit_distribution(intent: np.ndarray, f_max: float) -> np.ndarray:
    """f_lim (N, per axis) for an intent (the handle force, or a commanded velocity)."""
    return np.array(distribute(*np.asarray(intent, dtype=float).tolist(), f_max))


def limit_velocity(
    velocity: np.ndarray, tip_force: np.ndarray, intent: np.ndarray, params: LimitParams
) -> tuple[np.ndarray, np.ndarray]:
    """(limited velocity (3,), per-axis factors (3,)) by the law in the module docstring."""
    limits = distribute(*np.asarray(intent, dtype=float).tolist(), params.f_max)
    pairs = [
        limit_axis(v, f, lim, params.f_spring)
        for v, f, lim in zip(
            np.asarray(velocity, float).tolist(), np.asarray(tip_force, float).tolist(), limits, strict=True
        )
    ]
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
