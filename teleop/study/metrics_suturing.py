"""The suturing study's metrics (seed slide 68; docs/study_suturing.md): where the needle point
crosses the pad's surface, against the marked entry and exit points.

The needle point's track is the pad's record, `tissue/needle_pad` (columns: depth (m, > 0 below
the surface), force (N), point x, y, z (m)). The *entry* is the last tick before the deepest one
at which the depth turns positive (from <= 0), the *exit* the first tick after the deepest one at
which it turns back to <= 0: the point rests on the surface before the puncture (the fixtures
hold it within their band of the entry, across depth 0), and those touches are not the entry.
The crossing point is interpolated linearly between the ticks on either side, to depth 0. The
error is its distance (m) from the marked point; NaN when the point never goes in (or never
leaves).
"""

from __future__ import annotations

import math

import numpy as np

from sims.needle_pad_spec import NeedlePadSpec
from teleop.study.record import TrialRecord

CHANNEL = "tissue/needle_pad"


def crossings(depth: np.ndarray, points: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(entry, exit) crossing points (m, world) of a track of `depth` (N,) and `points` (N, 3):
    the last inward crossing (depth <= 0 then > 0) before the deepest tick and the first outward
    one (> 0 then <= 0) after it, each interpolated to depth 0; None where there is none."""
    if not len(depth) or not depth.max() > 0.0:
        return None, None
    deepest = int(np.argmax(depth))
    inside = depth > 0.0
    inward = np.flatnonzero(~inside[:deepest] & inside[1 : deepest + 1])
    if not len(inward):  # inside from the first tick: no crossing seen
        return None, None
    entry = _interpolate(depth, points, int(inward[-1]))
    outward = np.flatnonzero(inside[deepest:-1] & ~inside[deepest + 1 :])
    if not len(outward):
        return entry, None
    return entry, _interpolate(depth, points, deepest + int(outward[0]))


def _interpolate(depth: np.ndarray, points: np.ndarray, i: int) -> np.ndarray:
    """The point between ticks i and i + 1 where the depth is 0 (linear in the tick)."""
    d0, d1 = float(depth[i]), float(depth[i + 1])
    share = 0.0 if d1 == d0 else d0 / (d0 - d1)
    return points[i] + share * (points[i + 1] - points[i])


def _pad(record: TrialRecord) -> NeedlePadSpec | None:
    pads = [t for t in record.config.sim.tissues if isinstance(t, NeedlePadSpec)]
    return pads[0] if len(pads) == 1 else None


def _errors(record: TrialRecord) -> tuple[float, float]:
    pad = _pad(record)
    if pad is None or CHANNEL not in record.channels:
        return math.nan, math.nan
    _, values = record.channels[CHANNEL]
    values = np.asarray(values, dtype=float).reshape(len(values), -1)
    values = values[np.isfinite(values).all(axis=1)]
    entry, exit_point = crossings(values[:, 0], values[:, 2:5])
    entry_error = math.nan if entry is None else float(np.linalg.norm(entry - pad.entry))
    exit_error = math.nan if exit_point is None else float(np.linalg.norm(exit_point - pad.exit))
    return entry_error, exit_error


def entry_error(record: TrialRecord) -> float:
    """Distance (m) from the marked entry to the needle point's first inward crossing."""
    return _errors(record)[0]


def exit_error(record: TrialRecord) -> float:
    """Distance (m) from the marked exit to the first outward crossing after the entry."""
    return _errors(record)[1]


DEFINITIONS = (
    (
        "entry_error_m",
        "m",
        entry_error,
        "distance from the needle pad's marked entry to where the needle point last crosses its"
        " surface inward before its deepest tick (`tissue/needle_pad` depth from <= 0 to > 0,"
        " interpolated to depth 0); NaN when it never goes in",
        "entry error",
    ),
    (
        "exit_error_m",
        "m",
        exit_error,
        "distance from the marked exit to where the needle point first crosses the surface"
        " outward after its deepest tick (depth from > 0 to <= 0, interpolated); NaN when it"
        " never leaves",
        "exit error",
    ),
)
