"""Analytic surfaces for surface following (seed slide 105): closest point and outward normal."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from compliance.errors import FixtureError
from compliance.gains import as_vector3
from core.so3 import unit


class Surface(Protocol):
    """A surface that can report, for a world point, its closest point and outward unit normal."""

    def closest(self, point: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(closest point, outward normal) as float triples, world frame, m."""
        ...

    def closest_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) closest points and (N, 3) outward normals."""
        ...


@dataclass(frozen=True)
class Plane:
    """The plane through `point` (m) with outward unit `normal` (the free side)."""

    point: np.ndarray
    normal: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", as_vector3(self.point, "plane.point"))
        object.__setattr__(self, "normal", unit(self.normal, "plane.normal"))
        self.normal.setflags(write=False)

    def closest(self, point: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        px, py, pz = point.tolist()
        ox, oy, oz = self.point.tolist()
        nx, ny, nz = self.normal.tolist()
        height = (px - ox) * nx + (py - oy) * ny + (pz - oz) * nz
        return (px - height * nx, py - height * ny, pz - height * nz), (nx, ny, nz)

    def closest_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        height = (points - self.point) @ self.normal
        normals = np.broadcast_to(self.normal, points.shape)
        return points - height[:, None] * self.normal, normals


@dataclass(frozen=True)
class Sphere:
    """A sphere of `radius` (m) about `center` (m); outward is away from the centre.

    At the centre itself every direction is closest; +z is reported so the result is defined.
    """

    center: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_vector3(self.center, "sphere.center"))
        if not (isinstance(self.radius, int | float) and np.isfinite(self.radius) and self.radius > 0):
            raise FixtureError(f"sphere.radius: expected a positive number of metres, got {self.radius!r}")
        object.__setattr__(self, "radius", float(self.radius))

    def closest(self, point: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        px, py, pz = point.tolist()
        cx, cy, cz = self.center.tolist()
        dx, dy, dz = px - cx, py - cy, pz - cz
        norm = (dx * dx + dy * dy + dz * dz) ** 0.5
        if norm == 0.0:
            nx, ny, nz = 0.0, 0.0, 1.0
        else:
            nx, ny, nz = dx / norm, dy / norm, dz / norm
        r = self.radius
        return (cx + r * nx, cy + r * ny, cz + r * nz), (nx, ny, nz)

    def closest_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        offsets = points - self.center
        norms = np.linalg.norm(offsets, axis=1)
        normals = np.empty_like(offsets)
        at_center = norms == 0.0
        normals[~at_center] = offsets[~at_center] / norms[~at_center, None]
        normals[at_center] = (0.0, 0.0, 1.0)
        return self.center + self.radius * normals, normals
