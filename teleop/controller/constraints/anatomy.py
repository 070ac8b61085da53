"""Anatomy boundary constraints (seed slides 49-54): the tool shaft against a triangle mesh.

Each cycle, for sample points along the shaft (tip first), coal's BVH gives the nearest triangle
(`core.mesh.MeshQuery`: a distance query, never a loop over triangles). Where it is closer than
`threshold`, that triangle and its one-ring neighbours (triangles sharing a vertex,
`TriangleMesh.one_ring`) are candidate features: those whose plane lies within the threshold of
the point. Near-duplicate planes are pruned (normals within `merge_angle`, offsets within
`merge_distance`: the most restrictive survives), and each feature becomes a boundary row
n^T (P + dP - c) >= margin for the shaft point P where its plane is nearest over its sample's
segment of shaft (`segment_ends`), n the triangle's normal (the mesh's triangles face the free
space the tool moves in). At most `max_rows` rows, the most restrictive.

`reference_features` computes that from scratch, the readable definition. The cycle
(`features`) gives the same features incrementally, from what the last cycles found:
- a point is queried only if it may now lie within the threshold: its last queried distance
  minus how far it has moved since (the triangle inequality, whatever the motion: a jump too)
  is a lower bound on its distance, and where that bound is >= threshold the point can have no
  feature;
- most cycles not even those bounds are needed: a bound on how far any shaft point moved in the
  cycle (|d tip| + shaft length |d axis|, from the measured poses, so a fast motion or a jump
  counts in full) adds up to a travel, and the points whose bound cleared the threshold by more
  than that travel at the last full check cannot need a query; only the few points near the
  wall (`_HOT`) are checked each cycle;
- a queried point's BVH search is seeded with its last nearest point, whose distance bounds the
  new one from above (`MeshQuery`), so coal prunes all but the BVs near the wall;
- the one-ring of a nearest triangle, with its normals, plane offsets and similar pairs, is
  kept per triangle: the nearest triangle changes only when the point crosses into another's
  region; rows on the tip (d = 0) do not depend on the tool axis, and are kept per feature set.
The features, rows and clearance are the reference's, bit for bit (tests/test_controller_boundary.py,
which also walks the tool fast and by jumps); the row count stays capped at `max_rows`.

Features far along the surface from every sample's nearest point are not collected: space the
samples closer than the threshold (`sample_spacing`) so that each wall near the shaft is some
sample's nearest.

A `cut` plane (a port where the shaft enters the anatomy, open in the mesh: docs/study_sinus_boundary.md)
bounds the anatomy: a sample point on its outer side is out of the cavity, where no side of the
mesh is the free space, so its features give no row (a point above the roof, beside the opening,
lies behind the roof's planes: a row would pull the tool down through the roof). Its distance
still counts in `clearance` (a distance to the mesh, either side).

The opening's rim stands above that plane: the roof around the port is thick, and the walls of
the hole (the triangles `open_port` kept, each vertex at >= its radius R of the port's axis)
reach up to the rim's top, the farthest kept vertex along the axis within R + threshold of it
(computed once, here). A sample point in that band (past the cut, not past the top) gets no mesh
row but a cylinder row when `port_radius` is given: with rho its distance from the port's axis
and rho_hat its radial unit vector, the clearance is R - rho and the row
(-rho_hat) . dP >= margin - (R - rho), in the mesh rows' form (n = -rho_hat), where
R - rho - margin is below the threshold (docs/study_sinus_boundary.md). The cylinder is the
hole's outer bound: its walls' vertices lie at >= R (the constructor checks), and its flat
triangles' chords come inside it by at most e^2 / (8 R) (e the edge length: 0.3 um for 0.15 mm
triangles in a 9 mm hole). Above the top the shaft is free. These rows do not depend on the
incremental machinery (every band sample is evaluated every cycle: a few at most).
"""

from __future__ import annotations

import math
from time import perf_counter

import numpy as np

from core.mesh import MeshQuery, TriangleMesh
from core.so3 import skew
from teleop.controller.constraints.base import Constraint, Softness
from teleop.controller.state import CycleState

DEFAULT_MARGIN = 0.0005  # m: the clearance a boundary keeps unless its file says otherwise
_CACHE_SIZE = 65536  # entries per cache (one-rings: about 1 kB each); past it a cache starts afresh
_HOT = 0.00025  # m: points whose bound is within this of the threshold are checked every cycle
_ROUNDING = 1e-9  # m: covers the rounding of the points and of the travel (~1e-16 m)

# The features of a cycle: triangle indices (m,), each one's shaft distance behind the tip (m,)
# and that shaft point (m, 3), most restrictive first.
Features = tuple[np.ndarray, np.ndarray, np.ndarray]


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
        cut: tuple[np.ndarray, np.ndarray] | None = None,
        mesh: TriangleMesh | None = None,
        port_radius: float | None = None,
    ) -> None:
        """`max_rows` caps the rows per cycle (the most restrictive features are kept); `cut`:
        (point, unit normal) of a plane (m, the mesh's frame): points x with (x - point) . normal
        > 0 are outside the anatomy (the module's docstring); `mesh`: the TriangleMesh of
        `vertices` and `triangles` already built, else built; `port_radius` (m): the radius the
        mesh was opened by about the cut's axis, whose rim band gets cylinder rows (module doc)."""
        self.name = name
        # (point, normal) as six floats: `outside` runs on the hot path
        self._cut = None if cut is None else tuple(np.ravel(np.asarray(cut, dtype=float)).tolist())
        self.max_rows = max_rows
        if mesh is None or not (mesh.triangles is triangles or np.array_equal(mesh.triangles, triangles)):
            mesh = TriangleMesh(vertices, triangles)
        self.mesh = mesh
        self.threshold, self.margin = threshold, margin
        self._checked_below = threshold + _ROUNDING  # `_hot_queries`' test, conservative
        self.soft = soft
        self.samples = np.arange(0.0, shaft_length + 1e-12, sample_spacing)
        self._spacing, self._length = float(sample_spacing), float(shaft_length)
        self._sample_column = self.samples[:, None]
        # One tracking query per sample (each warm-starts from its own last answer), one BVH.
        self._queries = [MeshQuery(self.mesh) for _ in self.samples]
        self._cold = MeshQuery(self.mesh)  # the reference's: every query unseeded
        self._cos_merge, self._merge_distance = math.cos(merge_angle), merge_distance
        self._offsets = self.mesh.face_offsets
        self.mesh.one_ring(0)  # its vertex -> triangle map now, not in a cycle (0.2 s at 327,680)
        # triangle -> (its one-ring, their normals (r, 3), plane offsets (r,), similar pairs)
        self._rings: dict[int, tuple] = {}
        self._labels: tuple[str, ...] = ()
        self._label_cache: dict[tuple[int, ...], tuple[str, ...]] = {}
        self._reach = float(self.samples[-1])  # the farthest sample behind the tip, m
        self._last_pose: tuple[float, ...] | None = None  # the last cycle's tip and axis
        self._travel = math.inf  # m: a bound on any point's motion since the last full check
        self._calm = 0.0  # m: the travel below which the points not hot need no query
        self._hot: list[int] = []
        self._last_points = np.zeros((len(self.samples), 3))
        self._last_distances = np.full(len(self.samples), -np.inf)  # unknown: query first
        self._last_distance_list = self._last_distances.tolist()  # the same, as floats
        self._sample_list = self.samples.tolist()
        # triangles -> rows' coefficients, norms, normals, offsets, for rows all on the tip (d = 0)
        self._tip_rows: dict[tuple[int, ...], tuple[np.ndarray, ...]] = {}
        self._hole = None if port_radius is None else self._port_hole(cut, float(port_radius))
        self.rows_written, self._clearance = 0, math.nan  # the last cycle's rows; its clearance
        self.write_us = 0.0  # us: the last cycle's wall time building them (`write`)

    def sample_points(self, state: CycleState) -> np.ndarray:
        """The shaft's sample points (S, 3), tip first, `samples` m behind the tip."""
        return state.tip_position - self._sample_column * state.tool_axis

    def reference_features(self, state: CycleState) -> Features:
        """The features from scratch (the definition `features` keeps): every sample point's
        nearest triangle by an unseeded BVH query, its one-ring, the planes within the
        threshold, pruned and capped by `merge`."""
        normals = self.mesh.face_normals
        points = self.sample_points(state)
        triangles: list[np.ndarray] = []
        samples: list[np.ndarray] = []
        for k, point in enumerate(points):
            if self.outside(point):
                continue
            self._cold.forget()
            nearest, triangle = self._cold.closest_triangle(point)
            if np.linalg.norm(point - nearest) >= self.threshold:
                continue
            ring = self.mesh.one_ring(triangle)
            near = ring[np.abs(normals[ring] @ point - self._offsets[ring]) < self.threshold]
            triangles.append(near)
            samples.append(np.full(len(near), k))
        return self.merge(points, triangles, samples)

    def merge(self, points: np.ndarray, triangles: list[np.ndarray], samples: list[np.ndarray]) -> Features:
        """Per queried point, its candidate triangles and (as many) sample indices: the features,
        most restrictive first, near-duplicate planes pruned, at most `max_rows`."""
        if not triangles:
            return np.zeros(0, dtype=int), np.zeros(0), np.zeros((0, 3))
        normals = self.mesh.face_normals
        candidates = np.concatenate(triangles)
        sample = np.concatenate(samples)
        at = points[sample]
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
        kept = np.array(kept[: self.max_rows], dtype=int)  # int when empty too (a nan clearance)
        return candidates[kept], self.samples[sample[kept]], at[kept]

    def features(self, state: CycleState) -> Features:
        """The cycle's features, equal to `reference_features`, from the last cycles' answers
        (the module's docstring); updates `clearance`."""
        tip, axis = state.tip_position, state.tool_axis
        self._travel += self._motion(tip, axis)
        found = self._hot_queries(tip, axis) if self._travel < self._calm else None
        if found is None:
            found = self._all_queries(tip - self._sample_column * axis)
        near = [
            (k, point, candidates)
            for k, point, candidates in found
            if candidates is not None and not (self._cut is not None and self.outside(point))
        ]
        if len(near) == 1:  # one point near the wall: the common case, in plain Python
            return self._single(*near[0])
        points = self.sample_points(state)
        triangles = [ring[indices] for _, _, (ring, indices, _, _) in near]
        samples = [np.full(len(indices), k) for k, _, (_, indices, _, _) in near]
        return self.merge(points, triangles, samples)

    def outside(self, point: np.ndarray) -> bool:
        """Whether `point` (m) lies on the outer side of the cut (False without one)."""
        if self._cut is None:
            return False
        cx, cy, cz, nx, ny, nz = self._cut
        px, py, pz = point.tolist()
        return (px - cx) * nx + (py - cy) * ny + (pz - cz) * nz > 0.0

    def _motion(self, tip: np.ndarray, axis: np.ndarray) -> float:
        """A bound on how far any sample point has moved since the last cycle (inf at the first):
        a point d behind the tip moves by |d tip - d d axis| <= |d tip| + d |d axis|."""
        pose = (*tip.tolist(), *axis.tolist())
        last, self._last_pose = self._last_pose, pose
        if last is None:
            return math.inf
        x, y, z, a, b, c = pose
        lx, ly, lz, la, lb, lc = last
        # x * x, not x ** 2: a diverged (huge) tip gives inf or nan, a full check, no OverflowError
        x, y, z, a, b, c = x - lx, y - ly, z - lz, a - la, b - lb, c - lc
        return (x * x + y * y + z * z) ** 0.5 + self._reach * (a * a + b * b + c * c) ** 0.5

    def _all_queries(self, points: np.ndarray) -> list[tuple]:
        """Every sample's bound checked (numpy), the points that need it queried: (k, point,
        `_near`) each. Sets `clearance`, the hot points and the travel they leave the others."""
        # A wall that was `distance` away from a point that has moved by `moved` since is still
        # beyond the threshold if distance - moved >= threshold: no query needed there.
        moved = points - self._last_points
        bounds = self._last_distances - np.sqrt(np.einsum("ij,ij->i", moved, moved))
        # (not >=: a nan bound, after a non-finite tip, is no bound: that point is queried)
        queried = np.flatnonzero(~(bounds >= self.threshold)).tolist()
        found = [(k, points[k], self._near(k, points[k])) for k in queried]
        # The points not queried are farther than their bound, itself >= threshold.
        self._clearance = float(self._last_distances[queried].min() if queried else bounds.min())
        # From here each point's bound falls at most by the travel: those that stay clear of the
        # threshold by _HOT are not checked again until the travel has eaten the least margin.
        bounds[queried] = self._last_distances[queried]
        margins = bounds - self.threshold
        hot = margins < _HOT
        self._hot = np.flatnonzero(hot).tolist()
        self._calm = float(margins[~hot].min()) - _ROUNDING if len(self._hot) < len(margins) else math.inf
        self._travel = 0.0
        return found

    def _hot_queries(self, tip: np.ndarray, axis: np.ndarray) -> list[tuple] | None:
        """`_all_queries` when only the hot points can need a query (the others' bounds stay
        above the threshold by the travel): their bounds in floats. None when none of them needs
        one (the clearance is then the least bound of all: `_all_queries`)."""
        found = []
        clearance = math.inf
        (tx, ty, tz), (ax, ay, az) = self._last_pose[:3], self._last_pose[3:]
        for k in self._hot:
            d = self._sample_list[k]
            px, py, pz = tx - d * ax, ty - d * ay, tz - d * az  # the bits of sample_points' row
            lx, ly, lz = self._last_points[k].tolist()
            dx, dy, dz = px - lx, py - ly, pz - lz
            # `_all_queries`' test, but its sum is einsum's and may round 1 ulp apart: when in
            # doubt by _ROUNDING (far above that), the point is checked (a query changes nothing);
            # a nan bound too
            if not self._last_distance_list[k] - (dx * dx + dy * dy + dz * dz) ** 0.5 >= self._checked_below:
                point = np.array((px, py, pz))
                found.append((k, point, self._near(k, point)))
                clearance = min(clearance, self._last_distance_list[k])  # the new distance
        if not found:
            return None
        self._clearance = clearance
        return found

    def _near(self, k: int, point: np.ndarray) -> tuple | None:
        """Sample k's candidates at `point`: the one-ring of its nearest triangle, the ring's
        positions within the threshold, their clearances and the ring's similar pairs (None
        beyond the threshold). Records its distance for the next cycles' bounds."""
        nx, ny, nz, triangle = self._queries[k].closest(point)
        px, py, pz = point.tolist()
        dx, dy, dz = px - nx, py - ny, pz - nz
        distance = (dx * dx + dy * dy + dz * dz) ** 0.5  # the bits of |point - nearest| in numpy
        self._last_points[k], self._last_distances[k] = point, distance
        self._last_distance_list[k] = distance
        if distance >= self.threshold:
            return None
        ring, ring_normals, ring_offsets, similar = self._ring(triangle)
        # Each as its reference rounds it (matmul and einsum differ by an ulp, which decides ties
        # on a flat mesh): the ring's planes within reach as `reference_features` selects them,
        # the clearances `_single` orders and prunes by as `merge` computes them.
        threshold = self.threshold
        near = [i for i, c in enumerate((ring_normals @ point - ring_offsets).tolist()) if abs(c) < threshold]
        # ("ij,j->i" runs merge's "ij,ij->i" kernel on the point repeated, bit for bit: tested)
        clearance = (np.einsum("ij,j->i", ring_normals, point) - ring_offsets).tolist()
        return ring, near, clearance, similar

    def _single(self, k: int, point: np.ndarray, near: tuple) -> Features:
        """`merge` for the candidates of one point: the same greedy pruning, over the clearances
        already at hand and the similar normals of the ring found once."""
        ring, indices, clearance, similar = near
        kept: list[int] = []
        for i in sorted(indices, key=clearance.__getitem__):  # stable: as merge's argsort
            for j in kept:
                if similar[i][j] and abs(clearance[i] - clearance[j]) < self._merge_distance:
                    break
            else:
                kept.append(i)
                if len(kept) == self.max_rows:
                    break
        count = len(kept)
        at = point[None] if count == 1 else np.repeat(point[None], count, axis=0)
        return ring[kept], np.full(count, self.samples[k]), at

    def _ring(self, triangle: int) -> tuple:
        """The one-ring of `triangle` with its normals, plane offsets and which pairs of them
        lie within `merge_angle` (lists), kept once computed."""
        entry = self._rings.get(triangle)
        if entry is None:
            if len(self._rings) >= _CACHE_SIZE:
                self._rings.clear()
            ring = self.mesh.one_ring(triangle)
            normals = self.mesh.face_normals[ring]
            entry = (ring, normals, self._offsets[ring], (normals @ normals.T > self._cos_merge).tolist())
            self._rings[triangle] = entry
        return entry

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
        """`build`, timed: the cycle's `rows_written` and `write_us` (its wall time, us:
        `controller/boundary_us`); returns the row count."""
        start = perf_counter()
        k = self.build(state, coefficients, bound)
        self.write_us = (perf_counter() - start) * 1e6
        self.rows_written = k
        return k

    def build(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        """n^T (P + dP - c) >= margin per feature, normalized, P its sample's segment end
        (`segment_ends`); returns the row count."""
        triangles, distances, points = self.features(state)
        hole = None if self._hole is None else self._hole_features(state)
        if hole is not None and len(triangles) + len(hole[0]) > self.max_rows:
            keep = max(self.max_rows - len(hole[0]), 0)  # the mesh's least restrictive give way
            triangles, distances, points = triangles[:keep], distances[:keep], points[:keep]
        k = len(triangles)
        key = tuple(triangles.tolist())
        self._labels = self._row_labels(key)
        if k:
            self._mesh_rows(state, triangles, distances, points, key, coefficients, bound)
        if hole is None or not len(hole[0]):
            return k
        self._labels = self._labels + (f"{self.name}[port hole]",) * len(hole[0])
        return k + self._hole_rows(state, hole, coefficients[k:], bound[k:])

    def _mesh_rows(
        self,
        state: CycleState,
        triangles: np.ndarray,
        distances: np.ndarray,
        points: np.ndarray,
        key: tuple[int, ...],
        coefficients: np.ndarray,
        bound: np.ndarray,
    ) -> int:
        """The mesh features' rows into the first k rows (`build`); returns k."""
        k = len(triangles)
        distances, points = self.segment_ends(triangles, distances, points, state.tool_axis)
        on_tip = not any(distances.tolist())
        cached = self._tip_rows.get(key) if on_tip else None
        if cached is None:
            normals, offsets = self.mesh.face_normals[triangles], self._offsets[triangles]
            rows, norms = self._coefficients(normals, distances, state.tool_axis, coefficients[:k])
            if on_tip:
                self._cache_tip_rows(key, (rows.copy(), norms, normals, offsets))
        else:
            coefficients[:k], norms, normals, offsets = cached
        if k == 1:  # the common case: in floats, np.einsum's own order ((x + z) + y), ~6 us less
            (nx, ny, nz), (px, py, pz) = normals[0].tolist(), points[0].tolist()
            bound[0] = (self.margin - ((nx * px + nz * pz + ny * py) - float(offsets[0]))) / float(norms[0])
        else:
            clearance = np.einsum("ij,ij->i", normals, points) - offsets
            bound[:k] = (self.margin - clearance) / norms
        return k

    def _port_hole(self, cut, radius: float) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(point, unit axis, R, top): the hole's cylinder, R = `radius`, and the rim's top (m
        along the axis past the cut's point: the farthest kept vertex within R + threshold of
        the axis, 0 when none). Raises ValueError when a kept vertex in the band (0, top] lies
        inside R (the mesh was not opened by this radius) or without a cut."""
        if cut is None:
            raise ValueError("MeshBoundary: port_radius needs the cut (the port's point and axis)")
        if not radius > 0.0:
            raise ValueError(f"MeshBoundary: port_radius must be > 0 m, got {radius}")
        point, axis = (np.asarray(v, dtype=float) for v in cut)
        axis = axis / np.linalg.norm(axis)
        offset = self.mesh.vertices[np.unique(self.mesh.triangles)] - point
        along = offset @ axis
        across = np.linalg.norm(offset - along[:, None] * axis, axis=1)
        near = (along > 0.0) & (across < radius + self.threshold)
        top = float(along[near].max()) if near.any() else 0.0
        band = (along > 0.0) & (along <= top)
        if band.any() and float(across[band].min()) < radius:
            raise ValueError(
                f"MeshBoundary: a kept vertex {float(across[band].min())} m from the port's axis,"
                f" inside port_radius {radius} m: the mesh was not opened by that radius"
            )
        return point, axis, radius, top

    def _hole_features(self, state: CycleState) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The band's cylinder features: each sample's segment end farthest from the port's
        axis (as `segment_ends`: the row holds the whole segment), where it lies in the band and
        R - rho - margin < threshold: (distances (m,), rho_hat (m, 3), clearances R - rho (m,))
        and the points (m, 3)."""
        point, axis, radius, top = self._hole
        tool = state.tool_axis
        ends = np.minimum(self.samples + self._spacing, self._length)
        distances = np.concatenate((self.samples, ends))
        points = state.tip_position - distances[:, None] * tool - point
        along = points @ axis
        radial = points - along[:, None] * axis
        rho = np.sqrt(np.einsum("ij,ij->i", radial, radial))
        clearance = radius - rho
        live = (along > 0.0) & (along <= top) & (clearance - self.margin < self.threshold) & (rho > 0.0)
        count = len(self.samples)
        # per sample, the end nearer the cylinder (its least clearance) among those live
        pick = np.where(live[count:] & (~live[:count] | (clearance[count:] < clearance[:count])), 1, 0)
        chosen = np.arange(count) + pick * count
        chosen = chosen[live[chosen]]
        return distances[chosen], radial[chosen] / rho[chosen, None], clearance[chosen], points[chosen]

    def _hole_rows(self, state: CycleState, hole: tuple, coefficients: np.ndarray, bound: np.ndarray) -> int:
        """The cylinder rows (-rho_hat) . dP >= margin - (R - rho), normalized as the mesh's,
        into the first rows of `coefficients` and `bound`; returns their count."""
        distances, radial, clearance, _ = hole
        m = len(distances)
        _, norms = self._coefficients(-radial, distances, state.tool_axis, coefficients[:m])
        bound[:m] = (self.margin - clearance) / norms
        return m

    def segment_ends(
        self, triangles: np.ndarray, distances: np.ndarray, points: np.ndarray, axis: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Each feature's row point (its distance behind the tip, m, and the point): a sample d
        behind the tip stands for the shaft up to the next, [d, d + spacing] (the last: to the
        shaft's end), and its plane's clearance along it, n . (tip - x axis - c), is linear in
        x, least at one end: at d + spacing where n . axis > 0 (the shaft runs toward the
        plane), else at d. So the row holds the whole segment, not only the sample, off the
        plane (a wall oblique to the shaft, the roof beside the port, would otherwise lie
        between two samples up to spacing |n . axis| closer than the margin)."""
        slope = self.mesh.face_normals[triangles] @ axis
        if not (slope > 0.0).any():
            return distances, points
        shift = np.where(slope > 0.0, np.minimum(self._spacing, self._length - distances), 0.0)
        return distances + shift, points - shift[:, None] * axis

    @staticmethod
    def _coefficients(
        normals: np.ndarray, distances: np.ndarray, axis: np.ndarray, rows: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The normalized rows [n, d n^T [axis]x] into `rows` (a shaft point d behind the tip:
        constraints.shaft_coefficients), and the norms they were divided by."""
        rows[:, :3] = normals
        np.matmul(normals, skew(axis), out=rows[:, 3:])
        rows[:, 3:] *= distances[:, None]
        norms = np.sqrt(np.einsum("ij,ij->i", rows, rows))
        rows /= norms[:, None]
        return rows, norms

    def _cache_tip_rows(self, key: tuple[int, ...], entry: tuple[np.ndarray, ...]) -> None:
        """Keep (coefficients, norms, normals, offsets) of rows all on the tip."""
        if len(self._tip_rows) >= _CACHE_SIZE:
            self._tip_rows.clear()
        self._tip_rows[key] = entry

    def _row_labels(self, key: tuple[int, ...]) -> tuple[str, ...]:
        """`name[triangle t]` per row; the same triangles come back cycle after cycle."""
        labels = self._label_cache.get(key)
        if labels is None:
            if len(self._label_cache) >= _CACHE_SIZE:
                self._label_cache.clear()
            labels = tuple(f"{self.name}[triangle {t}]" for t in key)
            self._label_cache[key] = labels
        return labels
