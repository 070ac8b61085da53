"""The clearance of a straight tool to a triangle mesh: the smallest distance from the tool's
shaft (a capsule of the shaft's radius, from the tip back along the tool axis) and its tip bead (a
sphere, when wider than the shaft) to the mesh, negative when the tool is past the wall
(seed slides 49-54: the whole shaft, not only the tip, must stay clear of the anatomy;
docs/study_sinus_boundary.md).

Apart from the wall: coal's distance between the posed capsule and the mesh's BVH, exact (coal's
GJK, ~1e-9 m). Its search is seeded with an upper bound, the distance from the tool's axis to
the last tick's nearest mesh point (as `core.mesh.MeshQuery` does for a point), so that it
prunes every bounding volume farther than that: the tool moves little between ticks.

Past the wall: coal reports a collision (a distance <= 0, whose magnitude is its per-triangle
penetration, not how far the tool went past the wall: a shaft across a thin triangle can be
separated from it either way). The clearance is then the signed one: the least of s(x) - r(x)
over the tool's axis, s(x) = sign(n . (x - c)) |x - c| the signed distance of an axis point x to
the mesh (c its nearest mesh point, n that triangle's normal: the triangles face the free
space), r(x) the tool's radius there. The axis is walked from the tip: s is 1-Lipschitz, so from
a point with s(x) above the least found so far, b, the next s(x) - b of axis hold nothing below
b and are skipped; the step is at least `resolution`, and the least found is within half of it
of the true least. Points on the outer side of a `cut` plane (a port where the tool enters the
anatomy, open in the mesh) are not walked: there, no side of the mesh is the anatomy. The
clearance is the smaller of that least and coal's own (<= 0).

The sign from the face normal is right wherever adjacent triangles' normals are within 90
degrees (a point whose nearest point lies on an edge or a vertex lies in that feature's normal
cone, whose dot with each adjacent normal then has one sign): a smooth mesh such as the phantoms'.
"""

from __future__ import annotations

import math

import coal
import numpy as np

from core.mesh import MeshQuery, TriangleMesh

DEFAULT_RESOLUTION = 0.0002  # m: the walk's least step past the wall (the depth within half of it)


class ToolClearance:
    """The clearance (m) of a tool posed by its tip and axis to a fixed mesh (the module's
    docstring). One object follows one tool: it keeps the last answer to seed the next."""

    def __init__(
        self,
        mesh: TriangleMesh,
        shaft_length: float,
        shaft_radius: float,
        bead_radius: float = 0.0,
        *,
        cut: tuple[np.ndarray, np.ndarray] | None = None,
        resolution: float = DEFAULT_RESOLUTION,
    ) -> None:
        """`shaft_length` (m) from the tip along -axis, `shaft_radius` (m); `bead_radius` (m): the
        tip's sphere (inside the capsule's end when not wider than the shaft: then not queried);
        `cut`: (point, unit normal) of a plane, world frame: axis points x with
        (x - point) . normal > 0 are outside the anatomy (a port); `resolution` (m)."""
        if not (shaft_length > 0.0 and shaft_radius >= 0.0 and bead_radius >= 0.0 and resolution > 0.0):
            raise ValueError(
                f"ToolClearance: expected shaft_length > 0, radii >= 0 and resolution > 0 (m), got"
                f" {shaft_length!r}, {shaft_radius!r}, {bead_radius!r}, {resolution!r}"
            )
        self.mesh = mesh
        self.length, self.radius, self.resolution = (
            float(shaft_length),
            float(shaft_radius),
            float(resolution),
        )
        self._bvh = mesh.bvh  # ComputeDistance keeps raw pointers: hold the geometries
        self._capsule = coal.Capsule(self.radius, self.length)
        self._shaft = coal.ComputeDistance(self._bvh, self._capsule)
        self.bead_radius = float(bead_radius)
        self._sphere = coal.Sphere(self.bead_radius) if bead_radius > shaft_radius else None
        self._bead = None if self._sphere is None else coal.ComputeDistance(self._bvh, self._sphere)
        self._identity = coal.Transform3s()
        self._shaft_pose, self._bead_pose = coal.Transform3s(), coal.Transform3s()
        self._request, self._result = coal.DistanceRequest(), coal.DistanceResult()
        self._rotation = np.eye(3)
        self._center = np.zeros(3)
        self._nearest: tuple[float, float, float] | None = None  # the last shaft query's, on the mesh
        self._walker = MeshQuery(mesh)
        self._normals = mesh.face_normals
        self._cut = (
            None if cut is None else (np.asarray(cut[0], float).tolist(), np.asarray(cut[1], float).tolist())
        )

    def clearance(self, tip: tuple[float, float, float], axis: tuple[float, float, float]) -> float:
        """The tool's clearance (m): > 0 apart from the mesh, <= 0 touching or past it. `tip` (m)
        and the unit `axis` (along the shaft toward the tip), world frame."""
        shaft = self._shaft_distance(tip, axis)
        bead = self._bead_distance(tip) if self._bead is not None else math.inf
        distance = min(shaft, bead)
        if distance > 0.0:
            return distance
        return min(distance, self.walk(tip, axis))

    def _shaft_distance(self, tip: tuple[float, float, float], axis: tuple[float, float, float]) -> float:
        """coal's distance from the capsule to the mesh, its search seeded by the last nearest
        point (a bound from above); unseeded at the first tick, after a collision (no bound
        > 0) or if the seed finds nothing (it cannot: the bound is that point's distance)."""
        (tx, ty, tz), (ax, ay, az) = tip, axis
        half = 0.5 * self.length
        self._center[0], self._center[1], self._center[2] = tx - half * ax, ty - half * ay, tz - half * az
        self._pose(ax, ay, az)
        result = self._result
        bound = self._seed_bound(tip, axis)
        seeded = 0.0 < bound < math.inf
        if seeded:
            result.min_distance = bound
            self._shaft(self._identity, self._shaft_pose, self._request, result)
            seeded = result.min_distance < bound
        if not seeded:
            result.clear()
            self._shaft(self._identity, self._shaft_pose, self._request, result)
        self._nearest = tuple(result.getNearestPoint1().tolist())
        return result.min_distance

    def _seed_bound(self, tip: tuple[float, float, float], axis: tuple[float, float, float]) -> float:
        """The last nearest mesh point's distance to the posed capsule (m), a hair above (so that
        coal finds that point again below it); inf without a last point."""
        if self._nearest is None:
            return math.inf
        (px, py, pz), (tx, ty, tz), (ax, ay, az) = self._nearest, tip, axis
        dx, dy, dz = tx - px, ty - py, tz - pz
        along = min(max(dx * ax + dy * ay + dz * az, 0.0), self.length)  # the axis point's d
        ex, ey, ez = dx - along * ax, dy - along * ay, dz - along * az
        distance = (ex * ex + ey * ey + ez * ez) ** 0.5 - self.radius
        return distance * (1.0 + 1e-9) + 1e-12  # x * x: a non-finite tip gives nan, not an error

    def _pose(self, ax: float, ay: float, az: float) -> None:
        """The capsule's pose: its local z along the axis (either way: it is symmetric), about
        its centre `_center`. R = I + [v]x + [v]x^2 / (1 + c), v = z x a, c = z . a >= 0."""
        if az < 0.0:
            ax, ay, az = -ax, -ay, -az
        vx, vy, k = -ay, ax, 1.0 / (1.0 + az)
        rotation = self._rotation
        rotation[0, 0], rotation[0, 1], rotation[0, 2] = 1.0 - k * vy * vy, k * vx * vy, vy
        rotation[1, 0], rotation[1, 1], rotation[1, 2] = k * vx * vy, 1.0 - k * vx * vx, -vx
        rotation[2, 0], rotation[2, 1], rotation[2, 2] = -vy, vx, 1.0 - k * (vx * vx + vy * vy)
        self._shaft_pose.setRotation(rotation)
        self._shaft_pose.setTranslation(self._center)

    def _bead_distance(self, tip: tuple[float, float, float]) -> float:
        """coal's distance from the tip's sphere to the mesh (m), unseeded."""
        self._center[0], self._center[1], self._center[2] = tip
        self._bead_pose.setTranslation(self._center)
        result = self._result
        result.clear()
        self._bead(self._identity, self._bead_pose, self._request, result)
        return result.min_distance

    def signed_distance(self, point: np.ndarray) -> float:
        """s(x) (m): the distance of `point` to the mesh, negative behind the nearest triangle."""
        x, y, z, triangle = self._walker.closest(point)
        px, py, pz = point.tolist()
        dx, dy, dz = px - x, py - y, pz - z
        nx, ny, nz = self._normals[triangle].tolist()
        distance = (dx * dx + dy * dy + dz * dz) ** 0.5
        return distance if nx * dx + ny * dy + nz * dz >= 0.0 else -distance

    def walk(self, tip: tuple[float, float, float], axis: tuple[float, float, float]) -> float:
        """The least s(x) - r(x) over the tool's axis on the anatomy's side of the cut (m; inf if
        none of it is), walked from the tip (the module's docstring). Only points with s(x) <= r
        can be past the wall: from a point farther than the least found or r, what that margin
        spans is skipped."""
        (tx, ty, tz), (ax, ay, az) = tip, axis
        lo, hi = self._span(tip, axis)
        least = at_tip = math.inf  # of s(x); the radii are added at the end (the bead's at the tip)
        reach = max(self.bead_radius, self.radius)
        point = np.empty(3)
        d = lo
        while lo <= hi:  # (a loop of one exit: the far end, always sampled)
            point[0], point[1], point[2] = tx - d * ax, ty - d * ay, tz - d * az
            s = self.signed_distance(point)
            if d == 0.0:
                at_tip = s
            least = min(least, s)
            if not d < hi:  # (a nan pose: not <, so it ends too)
                break
            d = min(hi, d + max(self.resolution, s - min(least, reach)))
        return min(least - self.radius, at_tip - reach)

    def _span(self, tip: tuple[float, float, float], axis: tuple[float, float, float]) -> tuple[float, float]:
        """[lo, hi] (m): the distances d behind the tip whose axis points lie on the anatomy's
        side of the cut, (x(d) - point) . normal = alpha - d beta <= 0; the whole shaft without a
        cut; lo > hi when none."""
        if self._cut is None:
            return 0.0, self.length
        (cx, cy, cz), (nx, ny, nz) = self._cut
        (tx, ty, tz), (ax, ay, az) = tip, axis
        alpha = (tx - cx) * nx + (ty - cy) * ny + (tz - cz) * nz
        beta = ax * nx + ay * ny + az * nz
        if beta < 0.0:  # the shaft runs out toward the cut's outer side: d <= alpha / beta
            return 0.0, min(self.length, alpha / beta)
        if beta > 0.0:
            return max(0.0, alpha / beta), self.length
        return (0.0, self.length) if alpha <= 0.0 else (1.0, 0.0)
