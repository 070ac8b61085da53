"""Anatomy boundary constraints (seed slides 49-54): the tool shaft against a triangle mesh.

Each cycle, for sample points along the shaft (tip first), coal's BVH gives the nearest triangle
(`core.mesh.MeshQuery`: a distance query seeded with the last answer, never a loop over
triangles). Where it is closer than `threshold`, that triangle and its one-ring neighbours
(triangles sharing a vertex, `TriangleMesh.one_ring`) are candidate features: those whose plane
lies within the threshold of the point. Near-duplicate planes are pruned (normals within
`merge_angle`, offsets within `merge_distance`: the most restrictive survives), and each feature
becomes a boundary row n^T (P_k + dP_k - c) >= margin for its shaft point P_k, n the triangle's
normal (the mesh's triangles face the free space the tool moves in).

Features far along the surface from every sample's nearest point are not collected: space the
samples closer than the threshold (`sample_spacing`) so that each wall near the shaft is some
sample's nearest.
"""

from __future__ import annotations

import math

import numpy as np

from core.mesh import MeshQuery, TriangleMesh
from core.so3 import skew
from teleop.controller.constraints.base import Constraint, Softness
from teleop.controller.state import CycleState

DEFAULT_MARGIN = 0.0005  # m: the clearance a boundary keeps unless its file says otherwise


class MeshBoundary(Constraint):
    variable_rows = True
    measures_clearance = True

    def __init__(
        self,
        name: str,
        vertices: np.ndarray,
        triangles: np.ndarray,
        shaft_length: float,
        *,
        threshold: float = 0.002,
        margin: float = DEFAULT_MARGIN,
        sample_spacing: float = 0.002,
        merge_angle: float = math.radians(10.0),
        merge_distance: float = 0.0002,
        max_rows: int = 32,
        soft: Softness | None = None,
    ) -> None:
        """`max_rows` caps the rows per cycle (the most restrictive features are kept)."""
        self.name = name
        self.max_rows = max_rows
        self.mesh = TriangleMesh(vertices, triangles)
        self.threshold, self.margin = threshold, margin
        self.soft = soft
        self.samples = np.arange(0.0, shaft_length + 1e-12, sample_spacing)
        # One tracking query per sample (each warm-starts from its own last answer), one BVH.
        self._queries = [MeshQuery(self.mesh) for _ in self.samples]
        self._cos_merge = math.cos(merge_angle)
        self._merge_distance = merge_distance
        self._offsets = self.mesh.face_offsets
        self._labels: tuple[str, ...] = ()
        self._clearance = math.nan
        self._last_points = np.zeros((len(self.samples), 3))
        self._last_distances = np.full(len(self.samples), -np.inf)  # unknown: query first

    def features(self, state: CycleState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The features that become rows, most restrictive first: triangle indices (m,), the
        shaft distance behind the tip of each one's sample point (m,) and that point (m, 3)."""
        normals = self.mesh.face_normals
        triangles: list[np.ndarray] = []
        samples: list[np.ndarray] = []
        sample_points = state.tip_position - self.samples[:, None] * state.tool_axis
        # A wall that was `distance` away last cycle from a point that has moved by `moved` is
        # still beyond the threshold if distance - moved >= threshold: no query needed there.
        moved = np.sqrt(
            np.einsum("ij,ij->i", sample_points - self._last_points, sample_points - self._last_points)
        )
        bounds = self._last_distances - moved
        queried = np.flatnonzero(bounds < self.threshold)
        for k in queried:
            point = sample_points[k]
            nearest, triangle = self._queries[k].closest_triangle(point)
            offset = point - nearest
            distance = float(offset @ offset) ** 0.5
            self._last_points[k], self._last_distances[k] = point, distance
            if distance >= self.threshold:
                continue
            ring = self.mesh.one_ring(triangle)
            clearance = normals[ring] @ point - self._offsets[ring]
            near = ring[np.abs(clearance) < self.threshold]
            triangles.append(near)
            samples.append(np.full(len(near), k))
        # The points not queried are farther than their bound, itself >= threshold.
        self._clearance = float(self._last_distances[queried].min() if len(queried) else bounds.min())
        if not triangles:
            return np.zeros(0, dtype=int), np.zeros(0), np.zeros((0, 3))
        candidates = np.concatenate(triangles)
        sample = np.concatenate(samples)
        at = sample_points[sample]
        clearance = np.einsum("ij,ij->i", normals[candidates], at) - self._offsets[candidates]
        order = np.argsort(clearance, kind="stable")  # most restrictive first
        candidates, sample, at, clearance = candidates[order], sample[order], at[order], clearance[order]
        # A plane duplicates an earlier (more restrictive) one when their normals agree within
        # merge_angle and their clearances within merge_distance: keep the first of each group.
        candidate_normals = normals[candidates]
        duplicate = (candidate_normals @ candidate_normals.T > self._cos_merge) & (
            np.abs(clearance[:, None] - clearance[None, :]) < self._merge_distance
        )
        suppressed = np.zeros(len(candidates), dtype=bool)
        kept = []
        for i in range(len(candidates)):
            if not suppressed[i]:
                kept.append(i)
                suppressed |= duplicate[i]
        kept = np.array(kept[: self.max_rows])
        return candidates[kept], self.samples[sample[kept]], at[kept]

    @property
    def clearance(self) -> float:
        """The smallest distance (m) from the shaft points queried in the last cycle to the mesh
        (when none needed a query, the smallest lower bound of theirs, >= `threshold`); nan
        before the first cycle."""
        return self._clearance

    @property
    def row_count(self) -> int:
        return self.max_rows

    def labels(self) -> tuple[str, ...]:
        return self._labels

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        """n^T (P_k + dP_k - c) >= margin per feature, normalized; returns the row count."""
        triangles, distances, points = self.features(state)
        k = len(triangles)
        self._labels = tuple(f"{self.name}[triangle {t}]" for t in triangles.tolist())
        if not k:
            return 0
        normals = self.mesh.face_normals[triangles]
        rows = coefficients[:k]
        # [n, d n^T [axis]x] for a shaft point d behind the tip (constraints.shaft_coefficients)
        rows[:, :3] = normals
        np.matmul(normals, skew(state.tool_axis), out=rows[:, 3:])
        rows[:, 3:] *= distances[:, None]
        norms = np.sqrt(np.einsum("ij,ij->i", rows, rows))
        rows /= norms[:, None]
        clearance = np.einsum("ij,ij->i", normals, points) - self._offsets[triangles]
        bound[:k] = (self.margin - clearance) / norms
        return k
