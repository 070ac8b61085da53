"""SO(3) helpers, one implementation each: the skew matrix, unit vectors, a right-handed basis
completing an axis, rotations from quaternions, rotation checks and a batched Rodrigues log.

Scalar (float-unrolled) kernels run in the hot paths (every physics step, every controller
cycle); each sits next to its readable numpy reference and `tests/test_so3.py` says they agree.
The single-pose fixtures use `pinocchio.log3`; pinocchio has no batched log3, so the vectorised
evaluation uses `log3_many`, which the tests check against `pinocchio.log3`.
"""

from __future__ import annotations

import numpy as np

Rows = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]

_SMALL_ANGLE = 1e-4
_NEAR_PI = 1e-3


def unit(vector: object, what: str) -> np.ndarray:
    """Return `vector` normalised; a zero or non-finite vector is an error, not a guess."""
    array = np.asarray(vector, dtype=float).reshape(-1)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{what}: expected 3 finite numbers, got {vector!r}")
    norm = float(np.linalg.norm(array))
    if norm < 1e-12:
        raise ValueError(f"{what}: expected a non-zero direction, got {vector!r}")
    return array / norm


def skew(v: np.ndarray) -> np.ndarray:
    """[v]x, the (3, 3) matrix of the cross product: skew(a) @ b == a x b."""
    x, y, z = np.asarray(v, dtype=float).tolist()
    return np.array(((0.0, -z, y), (z, 0.0, -x), (-y, x, 0.0)))


def perpendicular_rows(
    nx: float, ny: float, nz: float
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Two unit vectors (u, v) completing the unit axis n to the right-handed frame (u, v, n):
    u = n x e / |n x e| with e the world axis least aligned with n, and v = n x u. The frame is
    continuous as long as that choice does not switch. Plain floats: this runs every cycle of a
    moving constraint. Reference: `perpendicular_basis`."""
    if abs(nx) <= abs(ny) and abs(nx) <= abs(nz):
        ux, uy, uz = 0.0, nz, -ny  # n x e_x
    elif abs(ny) <= abs(nz):
        ux, uy, uz = -nz, 0.0, nx  # n x e_y
    else:
        ux, uy, uz = ny, -nx, 0.0  # n x e_z
    length = (ux * ux + uy * uy + uz * uz) ** 0.5
    ux, uy, uz = ux / length, uy / length, uz / length
    return (ux, uy, uz), (ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux)


def perpendicular_basis(axis: np.ndarray) -> np.ndarray:
    """`perpendicular_rows` in numpy: the rows (u, v), (2, 3), of the unit `axis`'s basis."""
    n = np.asarray(axis, dtype=float)
    least = np.zeros(3)
    least[int(np.argmin(np.abs(n)))] = 1.0  # the first of equals, as the kernel's order
    u = np.cross(n, least)
    u /= np.linalg.norm(u)
    return np.stack((u, np.cross(n, u)))


def frame_rows_from_z_axis(nx: float, ny: float, nz: float) -> Rows:
    """Rows of the right-handed rotation (x, y, n) whose third column is the unit vector n:
    y = u and x = -v of `perpendicular_rows` (x = y x n). Plain floats."""
    (ux, uy, uz), (vx, vy, vz) = perpendicular_rows(nx, ny, nz)
    return ((-vx, ux, nx), (-vy, uy, ny), (-vz, uz, nz))


def frame_from_z_axis(z_axis: np.ndarray) -> np.ndarray:
    """`frame_rows_from_z_axis` as a (3, 3) array."""
    return np.array(frame_rows_from_z_axis(*np.asarray(z_axis, dtype=float).tolist()))


def frames_from_z_axes(z_axes: np.ndarray) -> np.ndarray:
    """Batched `frame_rows_from_z_axis` over (N, 3) unit vectors, returning (N, 3, 3)."""
    count = z_axes.shape[0]
    least = np.zeros((count, 3))
    least[np.arange(count), np.argmin(np.abs(z_axes), axis=1)] = 1.0
    y = np.cross(z_axes, least)
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    x = np.cross(y, z_axes)
    return np.stack((x, y, z_axes), axis=2)


def rotation_rows(x: float, y: float, z: float, w: float) -> Rows:
    """Rows of the rotation of a unit quaternion (x, y, z, w) (PyBullet's order), in plain
    floats. Reference: `rotation_from_quaternion`."""
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


def rotation_from_quaternion(quaternion_xyzw: np.ndarray) -> np.ndarray:
    """R = (w^2 - |v|^2) I + 2 v v^T + 2 w [v]x for the unit quaternion (v, w), (3, 3)."""
    q = np.asarray(quaternion_xyzw, dtype=float)
    v, w = q[:3], q[3]
    return (w * w - v @ v) * np.eye(3) + 2.0 * np.outer(v, v) + 2.0 * w * skew(v)


def check_rotation(matrix: object, what: str, tolerance: float = 1e-6) -> np.ndarray:
    """Return `matrix` as a (3, 3) rotation, or raise if it is not orthonormal with det +1."""
    array = np.asarray(matrix, dtype=float)
    if array.shape != (3, 3) or not np.all(np.isfinite(array)):
        raise ValueError(f"{what}: expected a finite 3x3 rotation matrix, got {matrix!r}")
    if np.max(np.abs(array.T @ array - np.eye(3))) > tolerance or np.linalg.det(array) < 0:
        raise ValueError(f"{what}: expected an orthonormal matrix with determinant +1")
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
