"""The few shapes the scene draws, as vertices and polylines (m, world): a square patch of a
plane, a circle, a line segment, and the convex polyhedron of a set of half-spaces."""

from __future__ import annotations

import itertools

import numpy as np

from core.so3 import perpendicular_basis


def plane_patch(point: np.ndarray, normal: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray]:
    """A square of side 2 `half` (m) on the plane through `point` with `normal`, centred at the
    point: its 4 corners (counter-clockwise about the normal) and 2 triangles."""
    normal = np.asarray(normal, dtype=float)
    u, v = perpendicular_basis(normal / np.linalg.norm(normal))
    if np.cross(u, v) @ normal < 0:
        u, v = v, u
    corners = [np.asarray(point, dtype=float) + half * (su * u + sv * v) for su, sv in _SQUARE]
    return np.array(corners), np.array([[0, 1, 2], [0, 2, 3]])


_SQUARE = ((-1, -1), (1, -1), (1, 1), (-1, 1))


def closed(points: np.ndarray) -> np.ndarray:
    """A polygon's outline as a polyline: its first point again at the end."""
    return np.vstack((points, points[:1]))


def circle(center: np.ndarray, normal: np.ndarray, radius: float, count: int = 64) -> np.ndarray:
    """`count` + 1 points around a circle (closed)."""
    normal = np.asarray(normal, dtype=float)
    u, v = perpendicular_basis(normal / np.linalg.norm(normal))
    angle = np.linspace(0.0, 2.0 * np.pi, count + 1)
    return np.asarray(center, dtype=float) + radius * (
        np.outer(np.cos(angle), u) + np.outer(np.sin(angle), v)
    )


def segment(point: np.ndarray, direction: np.ndarray, half: float) -> np.ndarray:
    """The line through `point` along `direction`, `half` (m) either side."""
    direction = np.asarray(direction, dtype=float)
    direction = direction / np.linalg.norm(direction)
    point = np.asarray(point, dtype=float)
    return np.array([point - half * direction, point + half * direction])


MAX_FACES = 64  # half-spaces of a polyhedron drawn; a sphere constraint of more is drawn as its sphere


def polyhedron(normals: np.ndarray, offsets: np.ndarray, tolerance: float = 1e-9) -> list[np.ndarray]:
    """The faces of the bounded convex polyhedron {x : n_i . x <= d_i}, each as its corners in
    order around the face (a face with fewer than 3 corners is left out). Corners are the points
    where three planes meet within every other half-space: at most C(64, 3) = 41,664 triples."""
    normals = np.asarray(normals, dtype=float)
    offsets = np.asarray(offsets, dtype=float)
    if len(normals) > MAX_FACES:
        raise ValueError(f"polyhedron of {len(normals)} half-spaces: at most {MAX_FACES} are drawn")
    triples = np.array(list(itertools.combinations(range(len(normals)), 3)))
    if not len(triples):
        return []
    matrices = normals[triples]
    determinants = np.linalg.det(matrices)
    regular = np.abs(determinants) > 1e-12
    triples, matrices = triples[regular], matrices[regular]
    corners = np.linalg.solve(matrices, offsets[triples][..., None])[..., 0]
    scale = 1.0 + np.abs(offsets).max()
    inside = (corners @ normals.T <= offsets + tolerance * scale).all(axis=1)
    corners = corners[inside]
    faces = []
    for normal, offset in zip(normals, offsets, strict=True):
        on = corners[np.abs(corners @ normal - offset) <= tolerance * scale * 10]
        on = _distinct(on, tolerance * scale * 10)
        if len(on) < 3:
            continue
        centre = on.mean(axis=0)
        u, v = perpendicular_basis(normal / np.linalg.norm(normal))
        angles = np.arctan2((on - centre) @ v, (on - centre) @ u)
        faces.append(on[np.argsort(angles)])
    return faces


def _distinct(points: np.ndarray, tolerance: float) -> np.ndarray:
    kept: list[np.ndarray] = []
    for point in points:
        if all(np.linalg.norm(point - other) > tolerance for other in kept):
            kept.append(point)
    return np.array(kept)


def fan(faces: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Convex polygons as one triangle mesh: vertices and a fan of triangles per face."""
    vertices, triangles, base = [], [], 0
    for face in faces:
        vertices.append(face)
        triangles += [[base, base + i, base + i + 1] for i in range(1, len(face) - 1)]
        base += len(face)
    if not vertices:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=int)
    return np.vstack(vertices), np.array(triangles)
