"""Triangle meshes and their closest-point queries through coal's BVH (seed slide 105)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np

from compliance.errors import FixtureError


@dataclass(frozen=True)
class TriangleMesh:
    """Vertices (V, 3) in m and triangles (T, 3) of vertex indices, counter-clockwise seen from
    outside, so that (b - a) x (c - a) is the outward normal."""

    vertices: np.ndarray
    triangles: np.ndarray

    def __post_init__(self) -> None:
        vertices = np.ascontiguousarray(self.vertices, dtype=float)
        triangles = np.ascontiguousarray(self.triangles, dtype=np.int64)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) < 3:
            raise FixtureError(f"mesh.vertices: expected an (V, 3) array with V >= 3, got {vertices.shape}")
        if not np.all(np.isfinite(vertices)):
            raise FixtureError("mesh.vertices: expected finite coordinates")
        if triangles.ndim != 2 or triangles.shape[1] != 3 or len(triangles) < 1:
            raise FixtureError(f"mesh.triangles: expected a (T, 3) array with T >= 1, got {triangles.shape}")
        if triangles.min() < 0 or triangles.max() >= len(vertices):
            raise FixtureError(
                f"mesh.triangles: indices must lie in [0, {len(vertices) - 1}], "
                f"got [{triangles.min()}, {triangles.max()}]"
            )
        normals = self._normals(vertices, triangles)
        for array in (vertices, triangles, normals):
            array.setflags(write=False)
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "triangles", triangles)
        object.__setattr__(self, "face_normals", normals)

    @staticmethod
    def _normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
        a, b, c = (vertices[triangles[:, i]] for i in range(3))
        normals = np.cross(b - a, c - a)
        lengths = np.linalg.norm(normals, axis=1)
        if np.any(lengths <= 0.0):
            bad = int(np.argmax(lengths <= 0.0))
            raise FixtureError(f"mesh.triangles[{bad}]: degenerate triangle (zero area)")
        return normals / lengths[:, None]

    @classmethod
    def load(cls, path: str | Path) -> TriangleMesh:
        """Read a Wavefront .obj (v and f records; polygons are fanned) or an .npz with
        `vertices` and `triangles` arrays."""
        path = Path(path)
        if path.suffix == ".npz":
            with np.load(path) as data:
                return cls(data["vertices"], data["triangles"])
        if path.suffix == ".obj":
            return cls(*_read_obj(path))
        raise FixtureError(f"{path}: expected a .obj or .npz mesh file")


def _read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    vertices: list[list[float]] = []
    triangles: list[list[int]] = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        try:
            if fields[0] == "v":
                vertices.append([float(x) for x in fields[1:4]])
            elif fields[0] == "f":
                # "f 1/1/1 2/2/2 3/3/3": the vertex index comes first; OBJ counts from 1.
                corners = [int(field.split("/")[0]) - 1 for field in fields[1:]]
                triangles.extend([corners[0], corners[i], corners[i + 1]] for i in range(1, len(corners) - 1))
        except ValueError as exc:
            raise FixtureError(f"{path}:{number}: cannot read {line!r}") from exc
    return np.array(vertices), np.array(triangles)


def write_obj(mesh: TriangleMesh, path: str | Path) -> None:
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in mesh.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.triangles]
    Path(path).write_text("\n".join(lines) + "\n")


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
    """Closest point on a triangle mesh through coal's OBBRSS BVH, and the outward face normal.

    The query is a zero-radius sphere; coal returns the unsigned distance, the closest point and
    the triangle index, from which the normal (and so the side) is read.
    """

    def __init__(self, mesh: TriangleMesh) -> None:
        self.mesh = mesh
        self._bvh = coal.BVHModelOBBRSS()
        self._bvh.beginModel(len(mesh.triangles), len(mesh.vertices))
        self._bvh.addVertices(mesh.vertices)
        self._bvh.addTriangles(mesh.triangles)
        self._bvh.endModel()
        # ComputeDistance keeps raw pointers to both geometries: hold them for its lifetime.
        self._query_point = coal.Sphere(0.0)
        self._distance = coal.ComputeDistance(self._bvh, self._query_point)
        self._mesh_pose = coal.Transform3s()
        self._query_pose = coal.Transform3s()
        self._request = coal.DistanceRequest()
        self._result = coal.DistanceResult()
        self._last_nearest: tuple[float, float, float] | None = None
        self._normals = mesh.face_normals.tolist()

    def closest_triangle(self, point: np.ndarray) -> tuple[np.ndarray, int]:
        """Closest point (3,) on the mesh and the index of the triangle it lies on.

        A tool moves little between cycles, so the previous closest point bounds the new
        distance from above: coal prunes every BV farther than the result's `min_distance`, and
        seeding it with that bound instead of infinity cuts the search several-fold. The answer
        is exact either way; if the bound finds nothing the query is repeated unbounded.
        """
        px, py, pz = point.tolist()
        self._query_pose.setTranslation(point)
        result = self._result
        last = self._last_nearest
        if last is not None:
            lx, ly, lz = last
            bound = ((px - lx) ** 2 + (py - ly) ** 2 + (pz - lz) ** 2) ** 0.5 * (1.0 + 1e-9) + 1e-12
            result.min_distance = bound
            self._distance(self._mesh_pose, self._query_pose, self._request, result)
            if result.min_distance >= bound:
                last = None
        if last is None:
            result.clear()
            self._distance(self._mesh_pose, self._query_pose, self._request, result)
        nearest = result.getNearestPoint1()
        self._last_nearest = tuple(nearest.tolist())
        return nearest, result.b1

    def forget(self) -> None:
        """Drop the previous answer, so the next query searches unbounded (a jump elsewhere)."""
        self._last_nearest = None

    def closest(self, point: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        nearest, triangle = self.closest_triangle(point)
        return tuple(nearest.tolist()), tuple(self._normals[triangle])

    def closest_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nearest = np.empty_like(points)
        triangles = np.empty(len(points), dtype=np.int64)
        for i, point in enumerate(points):
            nearest[i], triangles[i] = self.closest_triangle(point)
        return nearest, self.mesh.face_normals[triangles]
