"""Compliant surface contact with the Hunt-Crossley law, computed in Python (PyBullet soft bodies
fail at mm/mN scale: docs/references.md, "PyBullet").

F = k d^n + lambda d^n d_dot for penetration d >= 0 (m) and its rate d_dot (m/s): no force jump
at touch-down, and damping that vanishes with the depth. A surface only pushes: when a fast
withdrawal would make F negative the force is zero (the tissue does not pull the tool).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from core.checks import bounded, check_bounds
from sims.errors import SimError
from sims.tissue import Tissue, Vec3


@dataclass(frozen=True)
class HuntCrossleyParams:
    """stiffness k (N/m^n), exponent n (1 linear, 1.5 Hertzian), damping alpha (s/m), the
    Hunt-Crossley lambda as a multiple of k: lambda = alpha k, so F = k d^n (1 + alpha d_dot).
    Defaults: 10 mN at 1 mm depth; the damping term equals the spring term at an indentation
    rate of 1/alpha = 0.5 m/s."""

    stiffness: float = bounded(316.227766, low=0.0, unit="N/m^n")
    exponent: float = bounded(1.5, low=1.0)
    damping: float = bounded(2.0, low=0.0, unit="s/m")

    def __post_init__(self) -> None:
        check_bounds(self, "tissue", ("stiffness", "damping", "exponent"), error=SimError)

    def depth_at(self, force: float) -> float:
        """The static depth (m) at which the spring term reaches `force` (N)."""
        return (force / self.stiffness) ** (1.0 / self.exponent)

    def stiffness_at(self, force: float) -> float:
        """dF/dd (N/m) of the spring term at static force `force`: n k d^(n-1). It grows with
        depth (n >= 1), so its value at the limit bounds it below the limit."""
        return self.exponent * self.stiffness * self.depth_at(force) ** (self.exponent - 1.0)

    def damping_at(self, force: float) -> float:
        """dF/dd_dot (N s/m) at static force `force`: alpha k d^n = alpha F."""
        return self.damping * force

    def force(self, depth: float, rate: float) -> float:
        """Normal force magnitude (N) pushing the tool out; 0 out of contact."""
        if depth <= 0.0:
            return 0.0
        spring = self.stiffness * depth**self.exponent
        return max(spring * (1.0 + self.damping * rate), 0.0)


class ContactState(NamedTuple):
    """A contact's record (channel `tissue/contact`): penetration depth (m, > 0 inside) and the
    normal force magnitude (N)."""

    depth: float
    force: float


class _Contact(Tissue):
    """A Hunt-Crossley contact: its depth and normal force after the last step."""

    record = "contact"
    labels = ("depth [m]", "force [N]")
    depth = 0.0
    force_magnitude = 0.0

    def state(self) -> ContactState:
        return ContactState(self.depth, self.force_magnitude)


class SlabContact(_Contact):
    """A tissue slab filling the half-space below the plane through `point` with outward
    `normal`."""

    def __init__(self, point: np.ndarray, normal: np.ndarray, params: HuntCrossleyParams) -> None:
        normal = np.asarray(normal, dtype=float)
        if normal.shape != (3,) or np.linalg.norm(normal) < 1e-12:
            raise SimError(f"tissue.normal: expected a non-zero 3-vector, got {normal!r}")
        self.point = np.asarray(point, dtype=float)
        self.normal = normal / np.linalg.norm(normal)
        self._normal = tuple(self.normal.tolist())
        self._point = tuple(self.point.tolist())
        self.params = params
        self.depth = 0.0
        self.force_magnitude = 0.0

    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        nx, ny, nz = self._normal
        ox, oy, oz = self._point
        px, py, pz = tip
        vx, vy, vz = tip_velocity
        self.depth = nx * (ox - px) + ny * (oy - py) + nz * (oz - pz)
        self.force_magnitude = force = self.params.force(self.depth, -(nx * vx + ny * vy + nz * vz))
        return (force * nx, force * ny, force * nz)


class SphereContact(_Contact):
    """An eye or egg: a sphere of tissue pressed from outside."""

    def __init__(self, center: np.ndarray, radius: float, params: HuntCrossleyParams) -> None:
        if not (isinstance(radius, int | float) and radius > 0):
            raise SimError(f"tissue.radius: expected metres > 0, got {radius!r}")
        self.center = np.asarray(center, dtype=float)
        self._center = tuple(self.center.tolist())
        self.radius = float(radius)
        self.params = params
        self.depth = 0.0
        self.force_magnitude = 0.0

    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        cx, cy, cz = self._center
        ox, oy, oz = tip[0] - cx, tip[1] - cy, tip[2] - cz
        distance = math.sqrt(ox * ox + oy * oy + oz * oz)
        nx, ny, nz = (ox / distance, oy / distance, oz / distance) if distance > 0 else (0.0, 0.0, 1.0)
        self.depth = self.radius - distance
        vx, vy, vz = tip_velocity
        self.force_magnitude = force = self.params.force(self.depth, -(nx * vx + ny * vy + nz * vz))
        return (force * nx, force * ny, force * nz)


# The retina indented by the tool's tip (docs/tissue.md, "The substrate"): Hertz's sphere on an
# elastic half-space, F = (4/3) E / (1 - nu^2) R^(1/2) d^(3/2), with the retina's Young's modulus
# E = 2e4 Pa (Jones, Warner and Stevens 1992, bovine retina under graded traction), nu = 0.5
# (incompressible, assumed) and R = 0.45 mm, the default 20 G tool's tip bead (sims/urdf.py).
RETINA_YOUNGS_MODULUS = 2.0e4  # Pa
RETINA_POISSON_RATIO = 0.5
TIP_RADIUS = 0.00045  # m
RETINA_STIFFNESS = 4.0 / 3.0 * RETINA_YOUNGS_MODULUS / (1.0 - RETINA_POISSON_RATIO**2) * math.sqrt(TIP_RADIUS)


@dataclass(frozen=True)
class SubstrateParams(HuntCrossleyParams):
    """The Hunt-Crossley law of a membrane's substrate, with the retina's defaults: k = 754.25
    N/m^1.5 (Hertz, E = 20 kPa, a 0.45 mm tip: 7 mN at 0.44 mm), n = 1.5 (Hertz); the damping
    alpha is the slab's 2 s/m, no retinal measurement (docs/tissue.md, "The substrate")."""

    stiffness: float = bounded(RETINA_STIFFNESS, low=0.0, unit="N/m^n")
    exponent: float = bounded(1.5, low=1.0)
    damping: float = bounded(2.0, low=0.0, unit="s/m")


class Substrate(SlabContact):
    """The half-space under a membrane (record `substrate`): a slab through the membrane's front,
    which also keeps its peak force (N) and depth (m) over the physics steps for the summary."""

    record = "substrate"

    def __init__(self, point: np.ndarray, normal: np.ndarray, params: HuntCrossleyParams) -> None:
        super().__init__(point, normal, params)
        self.peak_force = 0.0
        self.max_depth = 0.0

    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        force = super().force_at(tip, tip_velocity, dt)
        if self.force_magnitude > self.peak_force:
            self.peak_force = self.force_magnitude
        if self.depth > self.max_depth:
            self.max_depth = self.depth
        return force

    def summary(self) -> dict[str, float]:
        return {"substrate_peak_force_n": self.peak_force, "substrate_max_depth_m": self.max_depth}
