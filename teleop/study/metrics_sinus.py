"""The sinus boundary study's metrics (seed slides 49-58; docs/study_sinus_boundary.md): the
tool's clearance to the true cavity (`anatomy/clearance`, negative past the wall), and the
anatomy boundary's rows and their build time per controller cycle. Each a float in SI units, NaN
when the trial did not record what it measures (no sinus phantom, or no boundary).
"""

from __future__ import annotations

import math

import numpy as np

from teleop.study.record import TrialRecord


def _channel(record: TrialRecord, entity: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(ticks, first column) of a channel, None when the trial did not record it."""
    if entity not in record.channels:
        return None
    ticks, values = record.channels[entity]
    values = np.asarray(values, dtype=float).reshape(len(ticks), -1)[:, 0]
    return np.asarray(ticks, dtype=np.int64), values


def _clearance(record: TrialRecord) -> np.ndarray | None:
    """`anatomy/clearance`'s finite values (m), None without the channel."""
    channel = _channel(record, "anatomy/clearance")
    if channel is None:
        return None
    values = channel[1]
    return values[np.isfinite(values)]


def true_clearance_min(record: TrialRecord) -> float:
    """The least `anatomy/clearance` (m) of the trial; NaN without it."""
    values = _clearance(record)
    return float(values.min()) if values is not None and values.size else math.nan


def penetration_depth(record: TrialRecord) -> float:
    """How far the tool went past the true wall at the deepest (m): max(0, -least clearance)."""
    least = true_clearance_min(record)
    return math.nan if math.isnan(least) else max(0.0, -least)


def penetration_time(record: TrialRecord) -> float:
    """The time (s) the tool spent past the true wall: ticks with `anatomy/clearance` < 0."""
    values = _clearance(record)
    return math.nan if values is None else float(np.count_nonzero(values < 0.0)) * record.tick_s


def _per_cycle(record: TrialRecord, entity: str) -> np.ndarray | None:
    """A channel's values on the controller's cycles (the ticks k with k % control_every == 0:
    each tick records its last cycle's figure), None without it."""
    channel = _channel(record, entity)
    if channel is None:
        return None
    every = int(getattr(record.config, "control_every", 1))
    ticks, values = channel
    values = values[ticks % every == 0]
    return values[np.isfinite(values)]


def _statistic(entity: str, reduce, scale: float = 1.0):
    """A metric: `reduce` of a channel's per-cycle values, times `scale`; NaN without it."""

    def compute(record: TrialRecord) -> float:
        values = _per_cycle(record, entity)
        return float(reduce(values)) * scale if values is not None and values.size else math.nan

    compute.__name__ = f"{entity.replace('/', '_')}_{reduce.__name__}"
    return compute


boundary_rows_mean = _statistic("controller/boundary_rows", np.mean)
boundary_rows_max = _statistic("controller/boundary_rows", np.max)
active_rows_mean = _statistic("controller/active_rows", np.mean)
active_rows_max = _statistic("controller/active_rows", np.max)
boundary_time_mean = _statistic("controller/boundary_us", np.mean, 1e-6)  # us -> s
boundary_time_max = _statistic("controller/boundary_us", np.max, 1e-6)

# (name, unit, compute, definition): teleop/study/metrics.py's `_DEFINITIONS` block for this study
DEFINITIONS = (
    (
        "true_clearance_min_m",
        "m",
        true_clearance_min,
        "the least `anatomy/clearance`: the tool's shaft (capsule) and tip bead against the TRUE"
        " cavity mesh, negative past the wall; NaN without a sinus phantom",
        "least clearance to the true wall",
    ),
    (
        "penetration_depth_m",
        "m",
        penetration_depth,
        "max(0, -true_clearance_min_m): how far the tool went past the true wall at the deepest",
        "penetration depth",
    ),
    (
        "penetration_time_s",
        "s",
        penetration_time,
        "the ticks with `anatomy/clearance` < 0, times the tick: the time past the true wall",
        "time past the wall",
    ),
    (
        "boundary_rows_mean",
        "1",
        boundary_rows_mean,
        "mean over the controller's cycles of `controller/boundary_rows`: the rows the anatomy"
        " boundaries wrote (MeshBoundary's features); NaN without a boundary",
        "boundary rows per cycle (mean)",
    ),
    (
        "boundary_rows_max",
        "1",
        boundary_rows_max,
        "the most `controller/boundary_rows` of a cycle; NaN without a boundary",
        "boundary rows per cycle (max)",
    ),
    (
        "active_rows_mean",
        "1",
        active_rows_mean,
        "mean over the cycles of `controller/active_rows`: the QP's active constraint rows (every"
        " constraint's: the boundary's, the joint and speed bounds')",
        "active rows per cycle (mean)",
    ),
    (
        "active_rows_max",
        "1",
        active_rows_max,
        "the most `controller/active_rows` of a cycle",
        "active rows per cycle (max)",
    ),
    (
        "boundary_time_mean_s",
        "s",
        boundary_time_mean,
        "mean over the cycles of `controller/boundary_us` (as s): the wall time the anatomy"
        " boundaries took to build their rows (the BVH queries, features and rows); NaN without one",
        "boundary-row time per cycle (mean)",
    ),
    (
        "boundary_time_max_s",
        "s",
        boundary_time_max,
        "the longest `controller/boundary_us` of a cycle (as s); NaN without a boundary",
        "boundary-row time per cycle (max)",
    ),
)
