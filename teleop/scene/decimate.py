"""A triangle mesh cut down to a number of triangles for the trace, by vertex clustering.

The trace carries a phantom's mesh once, as a static `Mesh3D`; the sinus cavity's 327,680
triangles would be 6 MB of the file. The vertices are snapped to a grid, each cell's vertices
merged at their mean, and the triangles that collapse (two corners in one cell) or repeat are
dropped. A closed surface of area A in cells of size h keeps about 2 A / h^2 triangles, which
gives the first cell size; a result still over the cap grows the cell and runs again. Clustering
keeps the shape to within a cell (docs/traces.md, "Scene"); it is for the eye, never for the
controller, which keeps the full mesh.
"""

from __future__ import annotations

import math

import numpy as np

MAX_TRIANGLES = 20_480  # an icosphere of 5 subdivisions: the skull ships whole, the sinus cut 16x


def surface_area(vertices: np.ndarray, triangles: np.ndarray) -> float:
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())


def decimate(
    vertices: np.ndarray, triangles: np.ndarray, max_triangles: int = MAX_TRIANGLES
) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3), triangles (m, 3)) with m <= `max_triangles`: the mesh as it is if it
    has no more, else clustered (the triangles keep their winding)."""
    vertices = np.asarray(vertices, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64)
    if len(triangles) <= max_triangles:
        return vertices, triangles
    cell = math.sqrt(2.0 * surface_area(vertices, triangles) / max_triangles)
    while True:
        merged, kept = cluster(vertices, triangles, cell)
        if len(kept) <= max_triangles:
            return merged, kept
        cell *= 1.05 * math.sqrt(len(kept) / max_triangles)


def cluster(vertices: np.ndarray, triangles: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """The mesh with its vertices merged per grid cell of size `cell` (m)."""
    cells = np.floor((vertices - vertices.min(axis=0)) / cell).astype(np.int64)
    span = cells.max(axis=0) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
    unique, index = np.unique(keys, return_inverse=True)
    counts = np.bincount(index, minlength=len(unique)).astype(float)
    merged = np.stack([np.bincount(index, vertices[:, i], len(unique)) for i in range(3)], axis=1)
    merged /= counts[:, None]
    faces = index[triangles]
    a, b, c = faces.T
    faces = faces[(a != b) & (b != c) & (c != a)]
    # a triangle and its copies (same corners, in any rotation) once
    order = np.sort(faces, axis=1)
    n = len(unique)
    _, first = np.unique((order[:, 0] * n + order[:, 1]) * n + order[:, 2], return_index=True)
    faces = faces[np.sort(first)]
    used, faces = np.unique(faces, return_inverse=True)
    return merged[used], faces.reshape(-1, 3)
