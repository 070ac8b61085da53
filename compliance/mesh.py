"""Surface following on a triangle mesh (seed slide 105): the mesh and its closest-point queries
are `core.mesh`'s; here they answer the `Surface` protocol (closest point, outward normal)."""

from __future__ import annotations

import numpy as np

from compliance.errors import FixtureError
from core.mesh import MeshQuery, TriangleMesh


def lumpy_sphere(
    radius: float, latitudes: int, longitudes: int, amplitude: float = 0.0, lobes: int = 5
) -> TriangleMesh:
    """A closed latitude-longitude sphere with smooth radial bumps, 2 M (L - 1) triangles for
    `latitudes` L and `longitudes` M; outward winding. For tests and benchmarks at any size."""
    if latitudes < 3 or longitudes < 3:
        raise FixtureError("lumpy_sphere: expected at least 3 latitudes and 3 longitudes")
    polar = np.linspace(0.0, np.pi, latitudes + 1)[1:-1]
    azimuth = np.linspace(0.0, 2.0 * np.pi, longitudes, endpoint=False)
    theta, phi = np.meshgrid(polar, azimuth, indexing="ij")
    scale = radius * (1.0 + amplitude * np.sin(lobes * theta) * np.cos(lobes * phi))
    ring = np.stack(
        (scale * np.sin(theta) * np.cos(phi), scale * np.sin(theta) * np.sin(phi), scale * np.cos(theta)),
        axis=-1,
    ).reshape(-1, 3)
    vertices = np.vstack(((0.0, 0.0, radius), ring, (0.0, 0.0, -radius)))
    south = len(vertices) - 1

    def index(row: np.ndarray, column: np.ndarray) -> np.ndarray:
        return 1 + row * longitudes + column % longitudes

    columns = np.arange(longitudes)
    north_cap = np.stack((np.zeros_like(columns), index(0, columns), index(0, columns + 1)), axis=1)
    rows, cols = np.meshgrid(np.arange(latitudes - 2), columns, indexing="ij")
    rows, cols = rows.ravel(), cols.ravel()
    a, b = index(rows, cols), index(rows + 1, cols)
    c, d = index(rows + 1, cols + 1), index(rows, cols + 1)
    band = np.concatenate((np.stack((a, b, c), axis=1), np.stack((a, c, d), axis=1)))
    last = latitudes - 2
    south_cap = np.stack(
        (np.full_like(columns, south), index(last, columns + 1), index(last, columns)), axis=1
    )
    return TriangleMesh(vertices, np.concatenate((north_cap, band, south_cap)))


class MeshSurface:
    """A triangle mesh as a `Surface`: the closest point (coal's BVH, warm-started from the
    previous answer) and the outward normal of the triangle it lies on, which tells the side."""

    def __init__(self, mesh: TriangleMesh) -> None:
        self.mesh = mesh
        self.query = MeshQuery(mesh)
        self._normals = mesh.face_normals.tolist()

    def closest(self, point: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        nearest, triangle = self.query.closest_triangle(point)
        return tuple(nearest.tolist()), tuple(self._normals[triangle])

    def closest_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nearest, triangles = self.query.closest_triangles(points)
        return nearest, self.mesh.face_normals[triangles]
