"""The guided peeling studies' metrics (seed slides 96-97; docs/study_strip_peel.md and
docs/study_circular_peel.md): where a steering front went (sims/membrane_steer.py) and the tip
with it, from the unnamed membrane's record `tissue/peel` (columns 5-7: the front's position, m)
and `tip/position`.

- The strip: the signed lateral offset (m) of the tip and of the front from the centreline, the
  line through the front's start along its initial heading, positive toward the soft side (the
  side of the centreline the membrane's soft direction points to); the time (s) to peel
  PEEL_LENGTH_M.
- The circle: the peeled outline's radius SD (m) about the intended centre, the centre of the
  least-squares circle through the operator's traced path (its first `trace_path` segment), and
  about the outline's own least-squares circle (Kasa's fit); the outline is the front's
  positions resampled every OUTLINE_STEP_M of peeled length (so a front that waits is not
  weighted by the time it waits).
Every metric is NaN where the trial has nothing to measure (no steering membrane, no path).
"""

from __future__ import annotations

import math

import numpy as np

from sims.membrane_steer import SteerPath
from teleop.study.record import TrialRecord

PEEL_LENGTH_M = 0.003  # the strip's "given length" (m): a few mm, as clinical peels are
OUTLINE_STEP_M = 5e-5  # the outline's sampling along the peeled length (m)
FRONT_COLUMNS = slice(5, 8)  # `tissue/peel`: front x, y, z (m), after the line front's five


def steering_spec(record: TrialRecord):
    """The session's first unnamed membrane with a steering front, or None."""
    for spec in record.config.sim.tissues:
        if getattr(spec, "name", None) is None and isinstance(getattr(spec, "path", None), SteerPath):
            return spec
    return None


def _peel(record: TrialRecord) -> np.ndarray | None:
    """`tissue/peel` (N, 9) of a steering membrane, None without one."""
    if steering_spec(record) is None or "tissue/peel" not in record.channels:
        return None
    _, values = record.channels["tissue/peel"]
    values = np.asarray(values, dtype=float)
    return values if values.ndim == 2 and values.shape[1] >= FRONT_COLUMNS.stop else None


def soft_side(spec) -> np.ndarray:
    """The unit in-plane normal to the initial heading h on the soft side: +-(z x h), signed so
    that the soft direction s has s . side >= 0 (z x h when s is along h)."""
    h = spec.path.direction
    side = np.array([-h[1], h[0], 0.0])
    soft = np.asarray(spec.params.soft_direction, dtype=float)
    return -side if float(soft @ side) < 0.0 else side


def _offset(record: TrialRecord, point: np.ndarray) -> float:
    spec = steering_spec(record)
    return float((point - spec.path.start) @ soft_side(spec))


def front_lateral_deviation(record: TrialRecord) -> float:
    """The front's last position's signed offset from the centreline (m), + toward the soft side."""
    peel = _peel(record)
    if peel is None or not np.isfinite(peel[-1, FRONT_COLUMNS]).all():
        return math.nan
    return _offset(record, peel[-1, FRONT_COLUMNS])


def tip_lateral_deviation(record: TrialRecord) -> float:
    """The tip's last position's signed offset from the centreline (m), + toward the soft side."""
    if _peel(record) is None or "tip/position" not in record.channels:
        return math.nan
    tip = np.asarray(record.channels["tip/position"][1], dtype=float).reshape(-1, 3)
    finite = tip[np.isfinite(tip).all(axis=1)]
    return _offset(record, finite[-1]) if len(finite) else math.nan


def time_to_peel(record: TrialRecord) -> float:
    """Seconds from the front's first advance (the first record with peeled length > 0) to the
    first with peeled length >= PEEL_LENGTH_M; NaN when it never gets there."""
    peel = _peel(record)
    if peel is None:
        return math.nan
    ticks = np.asarray(record.channels["tissue/peel"][0], dtype=np.int64)
    length = np.nan_to_num(peel[:, 0], nan=0.0)
    started, reached = np.flatnonzero(length > 0.0), np.flatnonzero(length >= PEEL_LENGTH_M)
    if not reached.size:
        return math.nan
    return float((ticks[reached[0]] - ticks[started[0]]) * record.tick_s)


def outline(peel: np.ndarray) -> np.ndarray:
    """The peeled edge (K, 2) (m, in the substrate plane): the front's (x, y) at every
    OUTLINE_STEP_M of peeled length (the first record at or past each), from 0 to the end."""
    length = np.nan_to_num(peel[:, 0], nan=0.0)
    marks = np.arange(0.0, length[-1] + 0.5 * OUTLINE_STEP_M, OUTLINE_STEP_M)
    rows = np.minimum(np.searchsorted(length, marks, side="left"), len(length) - 1)
    return peel[rows][:, FRONT_COLUMNS][:, :2]


def fit_circle(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Kasa's least-squares circle through (K, 2) points: the centre (2,) and radius (m), from
    x^2 + y^2 = 2 a x + 2 b y + c (linear least squares), r^2 = c + a^2 + b^2."""
    x, y = points[:, 0], points[:, 1]
    design = np.column_stack((2.0 * x, 2.0 * y, np.ones_like(x)))
    (a, b, c), *_ = np.linalg.lstsq(design, x * x + y * y, rcond=None)
    return np.array([a, b]), float(math.sqrt(max(c + a * a + b * b, 0.0)))


def intended_circle(record: TrialRecord) -> tuple[np.ndarray, float] | None:
    """The least-squares circle of the operator's first `trace_path` polyline (its points' x, y),
    None without one of at least 3 points."""
    for step in record.config.script.steps:
        if step.kind == "trace_path" and not step.wire and len(step.points) >= 3:
            return fit_circle(np.asarray(step.points, dtype=float)[:, :2])
    return None


def _outline_of(record: TrialRecord) -> np.ndarray | None:
    peel = _peel(record)
    if peel is None:
        return None
    edge = outline(peel)
    return edge if len(edge) >= 3 and np.isfinite(edge).all() else None


def outline_radius_sd(record: TrialRecord) -> float:
    """Sample SD (ddof 1) of the outline's distances from the intended centre (m)."""
    edge, circle = _outline_of(record), intended_circle(record)
    if edge is None or circle is None:
        return math.nan
    return float(np.std(np.linalg.norm(edge - circle[0], axis=1), ddof=1))


def outline_radius_sd_fit(record: TrialRecord) -> float:
    """Sample SD (ddof 1) of the outline's distances from its own least-squares circle's centre (m)."""
    edge = _outline_of(record)
    if edge is None:
        return math.nan
    centre, _ = fit_circle(edge)
    return float(np.std(np.linalg.norm(edge - centre, axis=1), ddof=1))


def outline_radius_error(record: TrialRecord) -> float:
    """The outline's mean distance from the intended centre less the intended radius (m):
    negative when the edge ran inside the intended circle."""
    edge, circle = _outline_of(record), intended_circle(record)
    if edge is None or circle is None:
        return math.nan
    return float(np.mean(np.linalg.norm(edge - circle[0], axis=1)) - circle[1])
