"""Point-based rigid registration (Arun, Huang and Blostein 1987; Horn 1987) and its error figures.

Given fiducials m_i in a model's frame and their measured positions p_i, the rigid transform
(R, t) minimizing sum |R m_i + t - p_i|^2 is: t = p_bar - R m_bar, with R the rotation that best
aligns the centred sets (the SVD solution, its reflection guarded: det R = +1). scipy's
`Rotation.align_vectors` solves that rotation (Kabsch's algorithm).

- FRE, the fiducial registration error: sqrt(mean |R m_i + t - p_i|^2) (m).
- TRE at a target r, the target registration error: |R r + t - r_true| (m).
With independent isotropic fiducial localization error of SD sigma per axis (FLE^2 = 3 sigma^2),
Fitzpatrick, West and Maurer (IEEE TMI 1998) give E[FRE^2] ~ (1 - 2 / N) FLE^2 and
E[TRE^2(r)] ~ FLE^2 / N (1 + (1/3) sum_k d_k^2 / f_k^2), d_k the target's distance from the
fiducials' k-th principal axis and f_k the fiducials' RMS distance from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation


@dataclass(frozen=True)
class RigidTransform:
    """x -> rotation @ x + translation (m)."""

    rotation: np.ndarray
    translation: np.ndarray

    def apply(self, points: np.ndarray) -> np.ndarray:
        """The transform of points (..., 3)."""
        return np.asarray(points, dtype=float) @ self.rotation.T + self.translation

    def invert(self, points: np.ndarray) -> np.ndarray:
        """The inverse transform of points (..., 3): rotation^T (x - translation)."""
        return (np.asarray(points, dtype=float) - self.translation) @ self.rotation


def register_points(model: np.ndarray, measured: np.ndarray) -> RigidTransform:
    """The least-squares rigid transform taking `model` (N >= 3, 3) onto `measured` (N, 3)."""
    model, measured = np.asarray(model, dtype=float), np.asarray(measured, dtype=float)
    if model.ndim != 2 or model.shape[1] != 3 or model.shape != measured.shape or len(model) < 3:
        raise ValueError(
            f"registration: expected two (N >= 3, 3) point sets, got {model.shape} and {measured.shape}"
        )
    if not (np.isfinite(model).all() and np.isfinite(measured).all()):
        raise ValueError("registration: the points must be finite")
    model_mean, measured_mean = model.mean(axis=0), measured.mean(axis=0)
    centred = model - model_mean
    if np.linalg.matrix_rank(centred, tol=1e-12 * max(float(np.abs(centred).max()), 1e-300)) < 2:
        raise ValueError("registration: the model's fiducials are collinear: no unique rotation")
    rotation, _ = Rotation.align_vectors(measured - measured_mean, centred)
    matrix = rotation.as_matrix()
    return RigidTransform(matrix, measured_mean - matrix @ model_mean)


def fiducial_registration_error(transform: RigidTransform, model: np.ndarray, measured: np.ndarray) -> float:
    """FRE (m): the RMS distance between the registered model fiducials and their measurements."""
    residual = transform.apply(model) - np.asarray(measured, dtype=float)
    return float(np.sqrt(np.mean(np.einsum("ij,ij->i", residual, residual))))


def expected_fre(sigma: float, count: int) -> float:
    """sqrt(E[FRE^2]) (m) for N fiducials with isotropic localization error sigma per axis."""
    return float(np.sqrt((1.0 - 2.0 / count) * 3.0 * sigma * sigma))


def expected_tre(sigma: float, fiducials: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """sqrt(E[TRE^2]) (m) at each target (M, 3) for fiducials (N, 3), error sigma per axis."""
    fiducials = np.asarray(fiducials, dtype=float)
    centre = fiducials.mean(axis=0)
    _, _, axes = np.linalg.svd(fiducials - centre)  # rows: the principal axes
    spread = fiducials - centre
    relative = np.asarray(targets, dtype=float).reshape(-1, 3) - centre
    ratio = np.zeros(len(relative))
    for axis in axes:
        f2 = np.mean(np.sum(spread**2, axis=1) - (spread @ axis) ** 2)  # RMS distance^2 from the axis
        d2 = np.sum(relative**2, axis=1) - (relative @ axis) ** 2
        ratio += d2 / f2
    return np.sqrt(3.0 * sigma * sigma / len(fiducials) * (1.0 + ratio / 3.0))
