"""Adhesion along a membrane's peel path: a seeded, smooth lognormal field with strong patches.

The membrane's critical energy release rate G_c w (N; the adhesion keys) is multiplied by a
factor f(u) of the peeled length u (m):

    f(u) = exp(sigma z(u) - sigma^2 / 2) * prod(patch factors covering u),
    sigma^2 = ln(1 + cv^2),

with z a stationary Gaussian process of unit variance and correlation exp(-(r / l_c)^2), l_c the
correlation length: white noise on a grid of spacing l_c / 8 convolved with a Gaussian kernel of
SD l_c / 2 (a kernel of SD s correlates exp(-r^2 / (4 s^2))), its weights normalized to unit
variance, and read between grid points by linear interpolation. Without patches E[f] = 1 and
the CV of f is `cv`: the adhesion keys keep their meaning as the mean. A patch multiplies f by
its factor over [position, position + length) (a step: the front arrests at a strong patch's
edge until the flap's energy release rate reaches the patch's G_c). cv = 0 and no patches: f = 1.
Beyond `extent` the field holds its last value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.checks import bounded, check_bounds
from sims.errors import SimError

GRID_PER_LENGTH = 8  # grid points per correlation length
KERNEL_SDS = 4  # the kernel is cut at 4 SDs each side
MAX_POINTS = 200_000  # of the tabulated field (a few MB)
MAX_PATCHES = 64  # each is checked every physics step


@dataclass(frozen=True)
class AdhesionPatch:
    """A strong (factor > 1) or weak (< 1) patch of the path: from `position` (m of peeled length)
    over `length` (m), G_c x `factor`."""

    position: float = bounded(0.0, low=0.0, unit="m of peeled length")
    length: float = bounded(0.001, low=0.0, strict=True, unit="m")
    factor: float = bounded(2.0, low=0.0, strict=True, unit="x G_c")

    def __post_init__(self) -> None:
        check_bounds(self, "tissue.adhesion_field.patches[]", error=SimError)


@dataclass(frozen=True)
class AdhesionFieldParams:
    """cv: the factor's coefficient of variation (0: uniform); correlation_length (m); seed;
    extent (m): the peeled length the field covers; patches: `AdhesionPatch`es."""

    cv: float = bounded(0.0, low=0.0, high=10.0, unit="")
    correlation_length: float = bounded(0.001, low=1e-6, unit="m")
    seed: int = bounded(0, low=0, integer=True, unit="")
    extent: float = bounded(0.05, low=0.0, strict=True, high=10.0, unit="m")
    patches: tuple[AdhesionPatch, ...] = ()

    def __post_init__(self) -> None:
        check_bounds(self, "tissue.adhesion_field", error=SimError)
        if self.extent / self.correlation_length * GRID_PER_LENGTH > MAX_POINTS:
            least = self.extent * GRID_PER_LENGTH / MAX_POINTS
            raise SimError(
                f"tissue.adhesion_field.correlation_length: expected at least extent / 25000"
                f" ({least:.3g} m), got {self.correlation_length}"
            )
        if len(self.patches) > MAX_PATCHES:
            raise SimError(
                f"tissue.adhesion_field.patches: expected at most {MAX_PATCHES}, got {len(self.patches)}"
            )


class AdhesionField:
    """f(u) of the module docstring, tabulated once; `factor(u)` runs every physics step."""

    def __init__(self, params: AdhesionFieldParams) -> None:
        self.params = params
        self.uniform = params.cv == 0.0 and not params.patches
        self.step = params.correlation_length / GRID_PER_LENGTH
        count = math.ceil(params.extent / self.step) + 1
        self.values = lognormal_factor(gaussian_field(count, self.step, params), params.cv).tolist()
        self.patches = tuple((p.position, p.position + p.length, p.factor) for p in params.patches)

    def factor(self, u: float) -> float:
        """f(u) (dimensionless) at a peeled length u (m)."""
        if self.uniform:
            return 1.0
        values, x = self.values, u / self.step
        if x <= 0.0:
            value = values[0]
        elif x >= len(values) - 1:
            value = values[-1]
        else:
            i = int(x)
            value = values[i] + (x - i) * (values[i + 1] - values[i])
        for start, end, factor in self.patches:
            if start <= u < end:
                value *= factor
        return value


def gaussian_field(count: int, step: float, params: AdhesionFieldParams) -> np.ndarray:
    """z at `count` grid points `step` apart: unit variance, correlation exp(-(r / l_c)^2)."""
    sd = 0.5 * params.correlation_length / step  # the kernel's SD, in grid steps
    half = math.ceil(KERNEL_SDS * sd)
    offsets = np.arange(-half, half + 1)
    weights = np.exp(-0.5 * (offsets / sd) ** 2)
    weights /= math.sqrt(float(weights @ weights))
    noise = np.random.default_rng(params.seed).standard_normal(count + 2 * half)
    return np.convolve(noise, weights, mode="valid")


def lognormal_factor(z: np.ndarray, cv: float) -> np.ndarray:
    """exp(sigma z - sigma^2 / 2), sigma^2 = ln(1 + cv^2): mean 1 and CV `cv` for standard z."""
    sigma = math.sqrt(math.log1p(cv * cv))
    return np.exp(sigma * z - 0.5 * sigma * sigma)
