"""Triangle meshes (seed slides 49-54, 105): one `TriangleMesh` value, its `.obj`/`.npz` files, and
closest-point and distance queries through coal's OBBRSS BVH.

The surface-following fixture (`compliance.MeshSurface`), the controller's anatomy boundary and
the phantoms all build on this. Triangles wind counter-clockwise seen from the side their
normal (b - a) x (c - a) faces: outward for a solid, into the cavity for the sinus phantom.
"""

from __future__ import annotations

import math
import zipfile
import zlib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import coal
import numpy as np

_OBJ_BLOCK = 16384  # rows formatted per write by `TriangleMesh.write_obj`


class MeshError(ValueError):
    """A mesh, given as arrays or read from a file, that breaks its definition. Messages name the
    file (and line) and what was expected; they never quote the file's contents."""


@dataclass(frozen=True, eq=False)
class TriangleMesh:
    """Vertices (V, 3) in m and triangles (T, 3) of vertex indices; the arrays are read-only.

    `face_normals` (T, 3) are the unit normals (b - a) x (c - a) / |...|; a zero-area triangle
    is an error, since it has no normal to report.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    face_normals: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        vertices = _coordinates(self.vertices)
        triangles = _indices(self.triangles, len(vertices))
        normals = _face_normals(vertices, triangles)
        for array in (vertices, triangles, normals):
            array.setflags(write=False)
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "triangles", triangles)
        object.__setattr__(self, "face_normals", normals)

    @classmethod
    def load(cls, path: str | Path) -> TriangleMesh:
        """Read a Wavefront .obj (UTF-8 text: `v` and `f` records, polygons fanned into
        triangles, other records ignored) or an .npz with `vertices` and `triangles` arrays."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix not in (".obj", ".npz"):
            raise MeshError(f"{path}: expected a .obj or .npz mesh file")
        vertices, triangles = _read_npz(path) if suffix == ".npz" else _read_obj(path)
        try:
            return cls(vertices, triangles)
        except MeshError as exc:
            raise MeshError(f"{path}: {exc}") from None

    def write_obj(self, path: str | Path) -> None:
        """Write as a Wavefront .obj, 9 significant digits: what `load` reads back."""
        # In blocks of rows: the whole file as Python strings and lists was ~65 MB at 327,680
        # triangles; the bytes written are the same.
        with Path(path).open("w") as file:
            for start in range(0, len(self.vertices), _OBJ_BLOCK):
                rows = self.vertices[start : start + _OBJ_BLOCK].tolist()
                file.write("".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in rows))
            for start in range(0, len(self.triangles), _OBJ_BLOCK):
                rows = self.triangles[start : start + _OBJ_BLOCK].tolist()
                file.write("".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in rows))

    @cached_property
    def bvh(self) -> coal.BVHModelOBBRSS:
        """coal's OBBRSS bounding-volume hierarchy, built once and shared by every query."""
        bvh = coal.BVHModelOBBRSS()
        bvh.beginModel(len(self.triangles), len(self.vertices))
        bvh.addVertices(self.vertices)
        bvh.addTriangles(self.triangles)
        bvh.endModel()
        return bvh

    @cached_property
    def face_offsets(self) -> np.ndarray:
        """(T,) plane offsets n^T a: a point p lies n^T p - offset (m) in front of a face's plane."""
        offsets = np.einsum("ij,ij->i", self.face_normals, self.vertices[self.triangles[:, 0]])
        offsets.setflags(write=False)
        return offsets

    @cached_property
    def _vertex_triangles(self) -> tuple[np.ndarray, np.ndarray]:
        """Vertex -> triangles as CSR: the triangles of vertex v are order[start[v]:start[v + 1]]."""
        corners = self.triangles.reshape(-1)
        order = np.argsort(corners, kind="stable")
        start = np.searchsorted(corners[order], np.arange(len(self.vertices) + 1))
        return order // 3, start

    def one_ring(self, triangle: int) -> np.ndarray:
        """Sorted indices of the triangles sharing a vertex with `triangle` (itself included)."""
        ring, start = self._vertex_triangles
        return np.unique(np.concatenate([ring[start[v] : start[v + 1]] for v in self.triangles[triangle]]))


def _coordinates(vertices: object) -> np.ndarray:
    array = np.asarray(vertices)
    if array.dtype.kind not in "iuf":
        raise MeshError(f"mesh.vertices: expected real numbers, got an array of dtype {array.dtype}")
    array = np.ascontiguousarray(array, dtype=float)
    if array.ndim != 2 or array.shape[1] != 3 or len(array) < 3:
        raise MeshError(f"mesh.vertices: expected an (V, 3) array with V >= 3, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise MeshError("mesh.vertices: expected finite coordinates")
    return array


def _indices(triangles: object, vertex_count: int) -> np.ndarray:
    array = np.asarray(triangles)
    if array.dtype.kind == "f" and np.all(np.isfinite(array)) and np.all(array == np.round(array)):
        array = array.astype(np.int64)  # whole numbers stored as floats are still indices
    if array.dtype.kind not in "iu":
        raise MeshError(
            f"mesh.triangles: expected integer vertex indices, got an array of dtype {array.dtype}"
        )
    array = np.ascontiguousarray(array, dtype=np.int64)
    if array.ndim != 2 or array.shape[1] != 3 or len(array) < 1:
        raise MeshError(f"mesh.triangles: expected a (T, 3) array with T >= 1, got {array.shape}")
    if array.min() < 0 or array.max() >= vertex_count:
        raise MeshError(
            f"mesh.triangles: indices must lie in [0, {vertex_count - 1}], got [{array.min()}, {array.max()}]"
        )
    return array


def _face_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    # Edges formed in place and dropped early: a 327,680-triangle mesh has 7.9 MB per (T, 3)
    # temporary, and the same operations in place give the same bits.
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    b -= a
    c -= a
    del a
    normals = np.cross(b, c)
    del b, c
    lengths = np.linalg.norm(normals, axis=1)
    if np.any(lengths <= 0.0):
        bad = int(np.argmax(lengths <= 0.0))
        raise MeshError(f"mesh.triangles[{bad}]: degenerate triangle (zero area)")
    normals /= lengths[:, None]
    return normals


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise MeshError(f"{path}: cannot read the file ({exc.strerror or type(exc).__name__})") from None


def _read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    try:
        text = _read_bytes(path).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MeshError(
            f"{path}: expected a Wavefront .obj as UTF-8 text, found a byte that is not UTF-8 at offset "
            f"{exc.start} (a binary file?)"
        ) from None
    vertices: list[list[float]] = []
    triangles: list[list[int]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        if fields[0] == "v":
            vertices.append(_obj_vertex(fields, path, number))
        elif fields[0] == "f":
            corners = _obj_face(fields, len(vertices), path, number)
            triangles.extend([corners[0], corners[i], corners[i + 1]] for i in range(1, len(corners) - 1))
    return np.array(vertices, dtype=float).reshape(-1, 3), np.array(triangles, dtype=np.int64).reshape(-1, 3)


def _obj_vertex(fields: list[str], path: Path, number: int) -> list[float]:
    # "v x y z [w]": the optional weight is not a coordinate.
    try:
        if len(fields) not in (4, 5):
            raise ValueError
        return [float(x) for x in fields[1:4]]
    except ValueError:
        raise MeshError(f"{path}:{number}: expected a vertex 'v x y z' of three numbers") from None


def _obj_face(fields: list[str], vertex_count: int, path: Path, number: int) -> list[int]:
    # "f 1/1/1 2/2/2 3/3/3": the vertex index comes first; OBJ counts from 1, or back from the
    # last vertex read when negative.
    try:
        indices = [int(field.split("/")[0]) for field in fields[1:]]
        if len(indices) < 3 or 0 in indices:
            raise ValueError
    except ValueError:
        raise MeshError(
            f"{path}:{number}: expected a face 'f i j k ...' of at least three vertex indices "
            "(1-based, or negative to count back)"
        ) from None
    return [i - 1 if i > 0 else vertex_count + i for i in indices]


def _read_npz(path: Path) -> tuple[np.ndarray, np.ndarray]:
    try:
        archive = np.load(path, allow_pickle=False)
    except OSError as exc:
        raise MeshError(f"{path}: cannot read the file ({exc.strerror or 'not a NumPy file'})") from None
    except (ValueError, EOFError, zipfile.BadZipFile):
        raise MeshError(
            f"{path}: expected an .npz archive (a zip of NumPy arrays), the file is not one"
        ) from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise MeshError(f"{path}: expected an .npz archive of arrays, found a single .npy array")
    with archive:
        arrays = []
        for key in ("vertices", "triangles"):
            if key not in archive.files:
                raise MeshError(f"{path}: expected an array named '{key}' in the archive, there is none")
            try:
                arrays.append(archive[key])
            except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error):
                raise MeshError(
                    f"{path}: the array '{key}' is damaged or not a plain numeric array"
                ) from None
    return arrays[0], arrays[1]


class MeshQuery:
    """Closest point on a mesh to a moving point, through coal's BVH (a zero-radius sphere
    query: coal returns the unsigned distance, the closest point and its triangle).

    One query object follows one point: a tool moves little between cycles, so the previous
    closest point bounds the new distance from above. coal prunes every BV farther than the
    result's `min_distance`, and seeding it with that bound instead of infinity cuts the search
    several-fold. The answer is exact either way (the controller caches the distances and relies
    on it); if the bound finds nothing the query is repeated unbounded.
    """

    def __init__(self, mesh: TriangleMesh) -> None:
        self.mesh = mesh
        # ComputeDistance keeps raw pointers to both geometries: hold them for its lifetime.
        self._bvh = mesh.bvh
        self._query_point = coal.Sphere(0.0)
        self._distance = coal.ComputeDistance(self._bvh, self._query_point)
        self._mesh_pose = coal.Transform3s()
        self._query_pose = coal.Transform3s()
        self._request = coal.DistanceRequest()
        self._result = coal.DistanceResult()
        self._last_nearest: tuple[float, float, float] | None = None

    def closest_triangle(self, point: np.ndarray) -> tuple[np.ndarray, int]:
        """Closest point (3,) on the mesh, m, and the index of the triangle it lies on."""
        x, y, z, triangle = self.closest(point)
        return np.array((x, y, z)), triangle

    def closest(self, point: np.ndarray) -> tuple[float, float, float, int]:
        """`closest_triangle` as plain floats, for callers that go on in floats: the closest
        point's x, y, z (m) and the triangle's index."""
        px, py, pz = point.tolist()
        self._query_pose.setTranslation(point)
        result = self._result
        last = self._last_nearest
        if last is not None:
            dx, dy, dz = px - last[0], py - last[1], pz - last[2]  # x * x: inf, not OverflowError
            bound = (dx * dx + dy * dy + dz * dz) ** 0.5 * (1.0 + 1e-9) + 1e-12
            if bound < math.inf:
                result.min_distance = bound
                self._distance(self._mesh_pose, self._query_pose, self._request, result)
                if result.min_distance >= bound:
                    last = None
            else:  # nan or inf (a non-finite point, now or last time): no bound, search unseeded
                last = None
        if last is None:
            result.clear()
            self._distance(self._mesh_pose, self._query_pose, self._request, result)
        x, y, z = self._last_nearest = tuple(result.getNearestPoint1().tolist())
        return x, y, z, result.b1

    def closest_triangles(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`closest_triangle` for (N, 3) points in turn: (N, 3) closest points, (N,) triangles."""
        nearest = np.empty_like(points, dtype=float)
        triangles = np.empty(len(points), dtype=np.int64)
        for i, point in enumerate(points):
            nearest[i], triangles[i] = self.closest_triangle(point)
        return nearest, triangles

    def signed_distance(self, point: np.ndarray) -> float:
        """n^T (p - closest), m, n the normal of the closest point's triangle: positive on the
        side the triangles face (outside a solid, inside the sinus cavity)."""
        nearest, triangle = self.closest_triangle(point)
        return float(self.mesh.face_normals[triangle] @ (point - nearest))

    def forget(self) -> None:
        """Drop the previous answer, so the next query searches unbounded (a jump elsewhere)."""
        self._last_nearest = None
