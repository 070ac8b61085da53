"""The guided peeling studies' metrics (seed slides 96-97; docs/study_strip_peel.md and
docs/study_circular_peel.md): where a steering front went (sims/membrane_steer.py) and the tip
with it, from the unnamed membrane's record `tissue/peel` (columns 5-7: the front's position, m)
and `tip/position`.

- The strip: the signed lateral offset (m) of the front from the centreline (the line through the
  front's start along its initial heading) when its peeled length reaches PEEL_LENGTH_M
  (interpolated), and the tip's at that time, positive toward the soft side (`soft_side`); the
  time (s) to peel PEEL_LENGTH_M.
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


def steering_tissue(sim):
    """A sim config's first unnamed membrane spec with a steering front, or None."""
    for spec in sim.tissues:
        if getattr(spec, "name", None) is None and isinstance(getattr(spec, "path", None), SteerPath):
            return spec
    return None


def steering_spec(record: TrialRecord):
    """The trial's first unnamed membrane with a steering front, or None."""
    return steering_tissue(record.config.sim)


def _peel(record: TrialRecord) -> np.ndarray | None:
    """`tissue/peel` (N, 9) of a steering membrane, None without one."""
    if steering_spec(record) is None or "tissue/peel" not in record.channels:
        return None
    _, values = record.channels["tissue/peel"]
    values = np.asarray(values, dtype=float)
    return values if values.ndim == 2 and values.shape[1] >= FRONT_COLUMNS.stop else None


def soft_side(spec) -> np.ndarray | None:
    """The unit in-plane normal to the initial heading h on the side of least resistance, or None
    when there is none. The least-resistance axis is the soft direction s's line (s and -s are
    one material axis: G_c goes with sin^2 phi), or its in-plane perpendicular z x s when
    adhesion_hard < adhesion_soft; run forward along h, that axis leans to the side
    sign((a . h)(a . n)) n, n = z x h. None when the product is 0 (the axis along or across h:
    no side) or hard == soft (isotropic)."""
    params = spec.params
    if params.adhesion_hard == params.adhesion_soft:
        return None
    h = np.asarray(spec.path.direction, dtype=float)
    n = np.array([-h[1], h[0], 0.0])
    axis = np.asarray(params.soft_direction, dtype=float)
    if params.adhesion_hard < params.adhesion_soft:
        axis = np.array([-axis[1], axis[0], 0.0])
    lean = float(axis @ h) * float(axis @ n)
    return None if lean == 0.0 else math.copysign(1.0, lean) * n


def _at_peel_length(record: TrialRecord) -> tuple[np.ndarray, float] | None:
    """The front's position (3,) (m) where its peeled length first reaches PEEL_LENGTH_M and the
    time (ticks, fractional) it did, both interpolated linearly between the two records around
    it; None when it is not reached (or the front's position is not finite there)."""
    peel = _peel(record)
    if peel is None:
        return None
    ticks = np.asarray(record.channels["tissue/peel"][0], dtype=float)
    length = np.nan_to_num(peel[:, 0], nan=0.0)
    reached = np.flatnonzero(length >= PEEL_LENGTH_M)
    if not reached.size:
        return None
    k = int(reached[0])
    if k == 0:
        point, tick = peel[0, FRONT_COLUMNS], ticks[0]
    else:
        w = (PEEL_LENGTH_M - length[k - 1]) / (length[k] - length[k - 1])
        point = peel[k - 1, FRONT_COLUMNS] + w * (peel[k, FRONT_COLUMNS] - peel[k - 1, FRONT_COLUMNS])
        tick = ticks[k - 1] + w * (ticks[k] - ticks[k - 1])
    return (point, float(tick)) if np.isfinite(point).all() else None


def _offset(record: TrialRecord, point: np.ndarray) -> float:
    spec = steering_spec(record)
    side = soft_side(spec)
    return math.nan if side is None else float((point - spec.path.start) @ side)


def front_lateral_deviation(record: TrialRecord) -> float:
    """The front's signed offset (m) from the centreline when its peeled length reaches
    PEEL_LENGTH_M, + toward the soft side; NaN when it does not, or without a side."""
    reached = _at_peel_length(record)
    return math.nan if reached is None else _offset(record, reached[0])


def tip_lateral_deviation(record: TrialRecord) -> float:
    """The tip's signed offset (m) from the centreline at the time the front's peeled length
    reaches PEEL_LENGTH_M (the tip's track interpolated there), + toward the soft side; NaN
    when it does not, or without a side."""
    reached = _at_peel_length(record)
    if reached is None or "tip/position" not in record.channels:
        return math.nan
    ticks, values = record.channels["tip/position"]
    ticks = np.asarray(ticks, dtype=float)
    tip = np.asarray(values, dtype=float).reshape(-1, 3)
    keep = np.isfinite(tip).all(axis=1)
    ticks, tip = ticks[keep], tip[keep]
    if not len(ticks) or not ticks[0] <= reached[1] <= ticks[-1]:
        return math.nan
    point = np.array([np.interp(reached[1], ticks, tip[:, i]) for i in range(3)])
    return _offset(record, point)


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
    x^2 + y^2 = 2 a x + 2 b y + c (linear least squares), r^2 = c + a^2 + b^2; NaN centre and
    radius when the design is rank-deficient (collinear points fit no circle)."""
    x, y = points[:, 0], points[:, 1]
    design = np.column_stack((2.0 * x, 2.0 * y, np.ones_like(x)))
    (a, b, c), _, rank, _ = np.linalg.lstsq(design, x * x + y * y, rcond=None)
    if rank < 3:  # collinear (or coincident) points: no circle
        return np.array([math.nan, math.nan]), math.nan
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
