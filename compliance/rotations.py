"""Rotation helpers: frames from an axis and a batched Rodrigues log.

The single-pose fixtures use `pinocchio.log3`; pinocchio has no batched log3, so the vectorised
evaluation uses `log3_many`, which the tests check against `pinocchio.log3`.
"""

from __future__ import annotations

import numpy as np

from compliance.errors import FixtureError

_SMALL_ANGLE = 1e-4
_NEAR_PI = 1e-3


def unit(vector: object, what: str) -> np.ndarray:
    """Return `vector` normalised; a zero or non-finite vector is an error, not a guess."""
    array = np.asarray(vector, dtype=float).reshape(-1)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise FixtureError(f"{what}: expected 3 finite numbers, got {vector!r}")
    norm = float(np.linalg.norm(array))
    if norm < 1e-12:
        raise FixtureError(f"{what}: expected a non-zero direction, got {vector!r}")
    return array / norm


def frame_rows_from_z_axis(nx: float, ny: float, nz: float) -> tuple[tuple[float, ...], ...]:
    """Rows of a right-handed rotation whose third column is the unit vector (nx, ny, nz).

    The x axis is the world axis least aligned with z, orthogonalised, so the frame is continuous
    as long as that choice does not switch. Plain floats: this runs every cycle of a moving fixture.
    """
    ax, ay, az = abs(nx), abs(ny), abs(nz)
    if ax <= ay and ax <= az:
        hx, hy, hz = 1.0, 0.0, 0.0
    elif ay <= az:
        hx, hy, hz = 0.0, 1.0, 0.0
    else:
        hx, hy, hz = 0.0, 0.0, 1.0
    along = hx * nx + hy * ny + hz * nz
    xx, xy, xz = hx - along * nx, hy - along * ny, hz - along * nz
    length = (xx * xx + xy * xy + xz * xz) ** 0.5
    xx, xy, xz = xx / length, xy / length, xz / length
    yx, yy, yz = ny * xz - nz * xy, nz * xx - nx * xz, nx * xy - ny * xx
    return ((xx, yx, nx), (xy, yy, ny), (xz, yz, nz))


def frame_from_z_axis(z_axis: np.ndarray) -> np.ndarray:
    """`frame_rows_from_z_axis` as a (3, 3) array."""
    return np.array(frame_rows_from_z_axis(*np.asarray(z_axis, dtype=float).tolist()))


def frames_from_z_axes(z_axes: np.ndarray) -> np.ndarray:
    """Batched `frame_rows_from_z_axis` over (N, 3) unit vectors, returning (N, 3, 3)."""
    count = z_axes.shape[0]
    helper = np.zeros((count, 3))
    helper[np.arange(count), np.argmin(np.abs(z_axes), axis=1)] = 1.0
    x = helper - np.sum(helper * z_axes, axis=1, keepdims=True) * z_axes
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z_axes, x)
    return np.stack((x, y, z_axes), axis=2)


def check_rotation(matrix: object, what: str, tolerance: float = 1e-6) -> np.ndarray:
    """Return `matrix` as a (3, 3) rotation, or raise if it is not orthonormal with det +1."""
    array = np.asarray(matrix, dtype=float)
    if array.shape != (3, 3) or not np.all(np.isfinite(array)):
        raise FixtureError(f"{what}: expected a finite 3x3 rotation matrix, got {matrix!r}")
    if np.max(np.abs(array.T @ array - np.eye(3))) > tolerance or np.linalg.det(array) < 0:
        raise FixtureError(f"{what}: expected an orthonormal matrix with determinant +1")
    return array


def log3_many(rotations: np.ndarray) -> np.ndarray:
    """Rodrigues vectors of (N, 3, 3) rotations, (N, 3), angle in [0, pi]."""
    R = rotations
    skew = np.stack((R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]), axis=1)
    cos_angle = np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) * 0.5, -1.0, 1.0)
    angle = np.arccos(cos_angle)
    sin_angle = np.sin(angle)
    factor = np.empty_like(angle)
    small = angle < _SMALL_ANGLE
    factor[small] = 0.5 + angle[small] ** 2 / 12.0
    regular = ~small
    factor[regular] = angle[regular] / (2.0 * sin_angle[regular])
    result = factor[:, None] * skew

    near_pi = angle > np.pi - _NEAR_PI
    if np.any(near_pi):
        result[near_pi] = _log3_near_pi(R[near_pi], angle[near_pi], skew[near_pi])
    return result


def _log3_near_pi(R: np.ndarray, angle: np.ndarray, skew: np.ndarray) -> np.ndarray:
    # R + R^T = 2 cos(a) I + 2 (1 - cos(a)) n n^T: read n from the largest diagonal term, since
    # the skew part 2 sin(a) n vanishes at pi.
    cos_angle = np.cos(angle)
    outer = (0.5 * (R + np.transpose(R, (0, 2, 1))) - cos_angle[:, None, None] * np.eye(3)) / (
        1.0 - cos_angle
    )[:, None, None]
    rows = np.arange(R.shape[0])
    pivot = np.argmax(np.diagonal(outer, axis1=1, axis2=2), axis=1)
    axis = outer[rows, pivot, :] / np.sqrt(np.maximum(outer[rows, pivot, pivot], 1e-300))[:, None]
    flip = np.sum(axis * skew, axis=1) < 0.0
    axis[flip] *= -1.0
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return angle[:, None] * axis
