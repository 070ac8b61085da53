"""The suturing study's metrics (seed slide 68; docs/study_suturing.md): where the needle point
crosses the pad's surface, against the marked entry and exit points; whether the task ended.

The needle point's track is the pad's record, `tissue/needle_pad` (columns: depth (m, > 0 below
the surface), force (N), point x, y, z (m)). The bite is anchored on the *dive*: the first tick
deeper than half the ideal bite's depth, s / 2 with s = r - sqrt(r^2 - (d/2)^2) (r the needle's
radius, d the entry-exit distance: the ideal circle's depth below the chord). The point rests on
the surface before the puncture (the fixtures hold it within their band of the entry, across
depth 0), and those touches are shallower: not the bite; a later dive (a re-dive, deeper or not)
is not the bite either. The *entry* is where the inside interval holding the dive tick begins
(its tick before has depth <= 0), the *exit* where it ends (its first tick after with depth
<= 0); each crossing is interpolated linearly between the ticks on either side, to depth 0.
A tick with a non-finite row is no side of a crossing: a crossing next to one (a gap in the
record) is NaN, never interpolated across the gap. The error is the crossing's distance (m)
from the marked point; NaN when the point never dives (or never leaves, or a gap hides it).
"""

from __future__ import annotations

import math

import numpy as np

from sims.needle_pad_spec import NeedlePadSpec
from teleop.study.record import TrialRecord

CHANNEL = "tissue/needle_pad"
DIVE_SHARE = 0.5  # of the ideal bite's depth: deeper than any touch the fixtures' band allows


def crossings(
    depth: np.ndarray, points: np.ndarray, dive: float
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(entry, exit) crossing points (m, world) of a track of `depth` (N,; NaN: no reading) and
    `points` (N, 3): the ends of the inside interval (depth > 0) holding the first tick deeper
    than `dive` (m), each interpolated to depth 0; None where the interval has no finite tick
    on that side (it starts at the first tick, ends at the last, or borders a gap)."""
    depth = np.asarray(depth, dtype=float)
    deeper = np.flatnonzero(depth > dive)  # NaN compares False: a gap is never the dive
    if not len(deeper):
        return None, None
    anchor = int(deeper[0])
    inside = depth > 0.0
    before = np.flatnonzero(~inside[:anchor])
    entry = None
    if len(before) and math.isfinite(depth[before[-1]]):
        entry = _interpolate(depth, points, int(before[-1]))
    after = np.flatnonzero(~inside[anchor:])
    exit_point = None
    if len(after) and math.isfinite(depth[anchor + after[0]]):
        exit_point = _interpolate(depth, points, anchor + int(after[0]) - 1)
    return entry, exit_point


def _interpolate(depth: np.ndarray, points: np.ndarray, i: int) -> np.ndarray:
    """The point between ticks i and i + 1 where the depth is 0 (linear in the tick)."""
    d0, d1 = float(depth[i]), float(depth[i + 1])
    share = 0.0 if d1 == d0 else d0 / (d0 - d1)
    return points[i] + share * (points[i + 1] - points[i])


def dive_depth(pad: NeedlePadSpec) -> float:
    """The depth (m) past which the point is in the bite: DIVE_SHARE of the ideal circle's
    depth below the entry-exit chord."""
    r, half = pad.needle.radius, 0.5 * float(np.linalg.norm(pad.exit - pad.entry))
    return DIVE_SHARE * (r - math.sqrt(r * r - half * half))


def _pad(record: TrialRecord) -> NeedlePadSpec | None:
    pads = [t for t in record.config.sim.tissues if isinstance(t, NeedlePadSpec)]
    return pads[0] if len(pads) == 1 else None


def _errors(record: TrialRecord) -> tuple[float, float]:
    pad = _pad(record)
    if pad is None or CHANNEL not in record.channels:
        return math.nan, math.nan
    _, values = record.channels[CHANNEL]
    values = np.asarray(values, dtype=float).reshape(len(values), -1)
    depth = np.where(np.isfinite(values).all(axis=1), values[:, 0], np.nan)  # a gap's row: NaN
    entry, exit_point = crossings(depth, values[:, 2:5], dive_depth(pad))
    entry_error = math.nan if entry is None else float(np.linalg.norm(entry - pad.entry))
    exit_error = math.nan if exit_point is None else float(np.linalg.norm(exit_point - pad.exit))
    return entry_error, exit_error


def entry_error(record: TrialRecord) -> float:
    """Distance (m) from the marked entry to where the bite's inside interval begins (the inward
    crossing just before the dive)."""
    return _errors(record)[0]


def exit_error(record: TrialRecord) -> float:
    """Distance (m) from the marked exit to where the bite's inside interval ends (the first
    outward crossing after the dive)."""
    return _errors(record)[1]


def task_completed(record: TrialRecord) -> float:
    """1 when the trial's task sequence reached its last phase, 0 when it stopped short; NaN
    without a task (the summary's `task_completed` null: the manual arm)."""
    value = record.summary.get("task_completed")
    return math.nan if value is None else float(bool(value))


_DIVE = (
    "the inside interval (`tissue/needle_pad` depth > 0) holding the first tick deeper than half"
    " the ideal bite's depth (r - sqrt(r^2 - (d/2)^2))/2"
)
DEFINITIONS = (
    (
        "entry_error_m",
        "m",
        entry_error,
        f"distance from the needle pad's marked entry to where the needle point crosses its surface"
        f" inward at the start of {_DIVE} (interpolated to depth 0); NaN when it never dives or a"
        " gap in the record hides the crossing",
        "entry error",
    ),
    (
        "exit_error_m",
        "m",
        exit_error,
        f"distance from the marked exit to where the needle point crosses the surface outward at the"
        f" end of {_DIVE} (interpolated); NaN when it never leaves or a gap hides the crossing",
        "exit error",
    ),
    (
        "task_completed",
        "1",
        task_completed,
        "1 when the task sequence ended in its last phase (summary `task_completed`), 0 when it"
        " stopped short (a WARN event names the phase); NaN without a task",
        "task completed",
    ),
)
