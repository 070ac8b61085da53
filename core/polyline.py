"""Points against a polyline: the nearest point on each segment and the distance to the curve."""

from __future__ import annotations

import numpy as np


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
    polyline = np.asarray(polyline, dtype=float)
    if polyline.ndim != 2 or polyline.shape[1] != 3 or len(polyline) < 2:
        raise ValueError(f"polyline: expected (M >= 2, 3) vertices, got shape {polyline.shape}")
    starts, segments = polyline[:-1], np.diff(polyline, axis=0)
    keep = np.einsum("ij,ij->i", segments, segments) > 0.0  # repeated vertices add no segment
    starts, segments = starts[keep], segments[keep]
    if not len(segments):
        raise ValueError("polyline: all its vertices are the same point")
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    result = np.empty(len(points))
    for begin in range(0, len(points), chunk):
        block = points[begin : begin + chunk]
        t = segment_parameters(block, starts, segments)
        nearest = starts[None, :, :] + t[:, :, None] * segments[None, :, :]
        gaps = block[:, None, :] - nearest
        result[begin : begin + chunk] = np.sqrt(np.einsum("nmk,nmk->nm", gaps, gaps).min(axis=1))
    return result
