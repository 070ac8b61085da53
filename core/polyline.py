"""Points against a polyline: the nearest point on each segment and the distance to the curve."""

from __future__ import annotations

import numpy as np


def polyline_segments(polyline: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The segments of a polyline (M >= 2 finite vertices, (M, 3)) that have a length: their
    starts, directions and squared lengths; ValueError for a polyline that is not one."""
    polyline = np.asarray(polyline, dtype=float)
    if polyline.ndim != 2 or polyline.shape[1] != 3 or len(polyline) < 2:
        raise ValueError(f"polyline: expected (M >= 2, 3) vertices, got shape {polyline.shape}")
    if not np.isfinite(polyline).all():
        raise ValueError("polyline: its vertices must be finite")
    starts, segments = polyline[:-1], np.diff(polyline, axis=0)
    squared = np.einsum("ij,ij->i", segments, segments)
    keep = squared > 0.0  # repeated vertices add no segment
    if not keep.any():
        raise ValueError("polyline: all its vertices are the same point")
    return starts[keep], segments[keep], squared[keep]


def segment_parameters(points: np.ndarray, starts: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """t in [0, 1] of the point of each segment s_i + t d_i nearest each point: (N, M) for
    points (N, 3) and M segments (starts, directions (M, 3), of non-zero length)."""
    relative = points[:, None, :] - starts[None, :, :]
    squared = np.einsum("ij,ij->i", segments, segments)
    return np.clip(np.einsum("nmk,mk->nm", relative, segments) / squared, 0.0, 1.0)


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """The distance (m) from each of the points (N, 3) to the polyline (M >= 2 vertices, (M, 3)):
    the smallest over its segments of |p - (s_i + t_i d_i)|. Chunked over the points so that a
    long trace against a long curve stays within a few MB. Non-finite points give NaN."""
    starts, segments, _ = polyline_segments(polyline)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    result = np.empty(len(points))
    for begin in range(0, len(points), chunk):
        block = points[begin : begin + chunk]
        t = segment_parameters(block, starts, segments)
        nearest = starts[None, :, :] + t[:, :, None] * segments[None, :, :]
        gaps = block[:, None, :] - nearest
        result[begin : begin + chunk] = np.sqrt(np.einsum("nmk,nmk->nm", gaps, gaps).min(axis=1))
    return result


NEAREST = 4  # midpoints examined per point in one vectorized query


class PolylineDistance:
    """`distance_to_polyline` for many batches of points against one polyline, each point
    against only the segments that can hold its nearest point (the readable form above is the
    reference; tests/test_polyline.py checks they agree).

    Why it is exact: the distance u to any one segment bounds the distance from above; a
    segment of midpoint m and half-length h is at least |p - m| - h away, so only segments with
    |p - m| <= u + max h can be nearer. A KD-tree (scipy's cKDTree) over the midpoints finds
    them in O(log M) a point instead of O(M): 250 points against the skull's 399-segment path
    cost about 7 ms brute force, 0.3 ms so. The NEAREST midpoints of every point are examined in
    one array (u: the nearest of their segments); a point whose ball holds more takes the whole
    ball."""

    def __init__(self, polyline: np.ndarray) -> None:
        from scipy.spatial import cKDTree

        self.starts, self.segments, self.squared = polyline_segments(polyline)
        half = 0.5 * np.sqrt(self.squared)
        self.reach = float(half.max())
        self.midpoints = cKDTree(self.starts + 0.5 * self.segments)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """The distance (m) from each of the points (N, 3); non-finite points give NaN."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        result = np.full(len(points), np.nan)
        finite = np.isfinite(points).all(axis=1)
        if not finite.any():
            return result
        inside = points[finite]
        # the NEAREST midpoints first, in one array: the nearest of their segments bounds the
        # distance from above (u); a point whose NEAREST-th midpoint is still within u + max h
        # may have more candidates, and takes all of its ball
        k = min(NEAREST, len(self.segments))
        gaps, which = self.midpoints.query(inside, k=k)
        gaps, which = gaps.reshape(len(inside), k), which.reshape(len(inside), k)
        nearest = self._distances(inside[:, None, :], which).min(axis=1)
        radius = (nearest + self.reach) * (1.0 + 1e-9) + 1e-12  # never short of a candidate by rounding
        more = np.flatnonzero(gaps[:, -1] <= radius) if k < len(self.segments) else []
        for i in more:
            ball = np.asarray(self.midpoints.query_ball_point(inside[i], radius[i]), dtype=np.intp)
            nearest[i] = self._distances(inside[i][None, None, :], ball[None, :]).min()
        result[finite] = nearest
        return result

    def _distances(self, points: np.ndarray, which: np.ndarray) -> np.ndarray:
        """|p - nearest point of segment `which`| for points (N, 1, 3) and indices (N, k)."""
        relative = points - self.starts[which]
        segments = self.segments[which]
        t = np.clip(np.einsum("nkj,nkj->nk", relative, segments) / self.squared[which], 0.0, 1.0)
        gaps = relative - t[..., None] * segments
        return np.sqrt(np.einsum("nkj,nkj->nk", gaps, gaps))
