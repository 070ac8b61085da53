"""Trial metrics: named functions of a finished trial (`TrialRecord`), each a float in SI units
(its name's suffix: _m, _s, _n, _m_s; a count has none), NaN when the trial has nothing to
measure (docs/study_metrics.md has every definition).

The script's parts are found with `operator/segment` (the segment each tick is in) and the
script's segment kinds: the *traced part* is the ticks of `trace_path` segments, the *task* the
ticks of every segment that is not a `hold`. A metric over ticks counts each tick as one tick
(`TrialRecord.tick_s`) of time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import signal

from teleop.controller.constraints.anatomy import DEFAULT_MARGIN as DEFAULT_MARGIN_M
from teleop.study import metrics_peel, metrics_suturing
from teleop.study.metrics_sinus import DEFINITIONS as SINUS_DEFINITIONS
from teleop.study.metrics_tissue import DEFINITIONS as TISSUE_DEFINITIONS
from teleop.study.record import TrialRecord

TUBE_RADIUS_M = 1e-3  # m: time_outside_tube_s counts the traced ticks farther from the path
TREMOR_BAND_HZ = (8.0, 12.0)  # physiological tremor's band (docs/operator.md, "Tremor")
TREMOR_ORDER = 4  # the Butterworth band-pass's order, as tests/test_freehand_tremor.py measures it
# s: the ticks this close to the run's start or end are left out of the tremor: the zero-phase
# filter's edge transient there (3 % low over a whole 3 s run of a 10 Hz sine, within 0.6 % without them)
TREMOR_EDGE_S = 0.25
PEEL_MOVING_M = 1e-9  # m a tick (1 um/s): a front that advanced less in a tick was at rest
UNITS = ("m", "s", "N", "m/s", "1")


@dataclass(frozen=True)
class Metric:
    """A named trial metric: `unit` (one of UNITS; "1": a count or a ratio), `doc` (its exact
    definition), `compute(record) -> float` (NaN when the trial has nothing to measure), `label`
    (what a plot's axis calls it; "" : its name)."""

    name: str
    unit: str
    doc: str
    compute: Callable[[TrialRecord], float]
    label: str = ""

    def __post_init__(self) -> None:
        if not self.name or not self.name.isidentifier():
            raise ValueError(f"metric name {self.name!r}: expected an identifier")
        if self.unit not in UNITS:
            raise ValueError(f"metric {self.name}: unit {self.unit!r}: expected one of {', '.join(UNITS)}")
        if not self.doc.strip():
            raise ValueError(f"metric {self.name}: expected a definition (doc)")


# --- channels ----------------------------------------------------------------------------------


def _values(record: TrialRecord, entity: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(ticks, values (N, k)) of a channel, None when the trial did not record it."""
    if entity not in record.channels:
        return None
    ticks, values = record.channels[entity]
    return np.asarray(ticks, dtype=np.int64), np.asarray(values, dtype=float).reshape(len(ticks), -1)


def _norm(record: TrialRecord, entity: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(ticks, |row|) of a vector channel."""
    channel = _values(record, entity)
    return None if channel is None else (channel[0], np.linalg.norm(channel[1], axis=1))


def _segment_ticks(record: TrialRecord, wanted: Callable[[str], bool]) -> np.ndarray:
    """The ticks whose `operator/segment` is a segment of a kind `wanted` accepts (sorted)."""
    channel = _values(record, "operator/segment")
    if channel is None:
        return np.empty(0, dtype=np.int64)
    indices = [i for i, kind in enumerate(record.segment_kinds) if wanted(kind)]
    ticks, segment = channel[0], channel[1][:, 0]
    return ticks[np.isin(segment, np.asarray(indices, dtype=float))]


def traced_ticks(record: TrialRecord) -> np.ndarray:
    """The ticks of the script's `trace_path` segments: the traced part of the path."""
    return _segment_ticks(record, lambda kind: kind == "trace_path")


def task_ticks(record: TrialRecord) -> np.ndarray:
    """The ticks of the script's task: its segments that are not a `hold`."""
    return _segment_ticks(record, lambda kind: kind != "hold")


def _at(channel: tuple[np.ndarray, np.ndarray] | None, ticks: np.ndarray) -> np.ndarray:
    """A channel's (N, k) values at `ticks` that it has (the others left out)."""
    if channel is None:
        return np.empty((0, 1))
    own, values = channel
    return values[np.isin(own, ticks)]


def _finite(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float).ravel()
    return values[np.isfinite(values)]


def _summary_number(record: TrialRecord, key: str) -> float:
    """A number of the run's summary; NaN when it is null or absent (the trial has none)."""
    value = record.summary.get(key)
    return math.nan if value is None else float(value)


# --- path tracing ------------------------------------------------------------------------------


def _traced_distance(record: TrialRecord) -> np.ndarray:
    """`task/path_distance` (m) on the traced ticks, its finite samples."""
    return _finite(_at(_values(record, "task/path_distance"), traced_ticks(record)))


def path_error_mean(record: TrialRecord) -> float:
    distance = _traced_distance(record)
    return float(distance.mean()) if distance.size else math.nan


def path_error_sd(record: TrialRecord) -> float:
    distance = _traced_distance(record)
    return float(distance.std(ddof=1)) if distance.size > 1 else math.nan


def path_error_max(record: TrialRecord) -> float:
    distance = _traced_distance(record)
    return float(distance.max()) if distance.size else math.nan


def time_outside_tube(record: TrialRecord) -> float:
    distance = _traced_distance(record)
    return float(np.count_nonzero(distance > TUBE_RADIUS_M) * record.tick_s) if distance.size else math.nan


def completion(record: TrialRecord) -> float:
    """First task tick to last task tick, inclusive; NaN when the run ended inside the task."""
    channel, ticks = _values(record, "operator/segment"), task_ticks(record)
    if channel is None or not ticks.size or ticks[-1] >= channel[0][-1]:
        return math.nan
    return float((ticks[-1] - ticks[0] + 1) * record.tick_s)


# --- forces ------------------------------------------------------------------------------------


def peak_tissue_force(record: TrialRecord) -> float:
    force = _norm(record, "tissue/force")
    finite = _finite(force[1]) if force is not None else np.empty(0)
    return float(finite.max()) if finite.size else math.nan


def force_limit(record: TrialRecord) -> float:
    """The limit (N) of `scaling/force_limit`; NaN when the trial ran without one."""
    limit = _values(record, "scaling/force_limit")
    finite = _finite(limit[1]) if limit is not None else np.empty(0)
    return float(finite[0]) if finite.size else math.nan


def time_above_limit(record: TrialRecord) -> float:
    force, limit = _norm(record, "tissue/force"), force_limit(record)
    if force is None or not math.isfinite(limit):
        return math.nan
    return float(np.count_nonzero(force[1] > limit) * record.tick_s)


# --- the membrane ------------------------------------------------------------------------------


def peeled_length(record: TrialRecord) -> float:
    return _summary_number(record, "peeled_length_m")


def mean_peel_rate(record: TrialRecord) -> float:
    """Peeled length over the time the front moved (ticks it advanced > PEEL_MOVING_M)."""
    peel = _values(record, "tissue/peel")
    if peel is None:
        return math.nan
    length = peel[1][:, 0]
    length = length[np.isfinite(length)]
    if length.size < 2:
        return math.nan
    steps = np.diff(length)
    moving = np.count_nonzero(steps > PEEL_MOVING_M) * record.tick_s
    return float((length[-1] - length[0]) / moving) if moving > 0.0 else math.nan


# --- tremor ------------------------------------------------------------------------------------


def tremor_band(position: np.ndarray, tick_s: float) -> np.ndarray:
    """`position` (N, 3) (m) band-passed to TREMOR_BAND_HZ: an order-4 Butterworth, zero-phase
    (`sosfiltfilt`, the filter run forward and back), as tests/test_freehand_tremor.py does."""
    sos = signal.butter(TREMOR_ORDER, TREMOR_BAND_HZ, btype="bandpass", fs=1.0 / tick_s, output="sos")
    return signal.sosfiltfilt(sos, position, axis=0)


def tremor_rms(record: TrialRecord) -> float:
    """The RMS per axis, sqrt(mean |x_bp|^2 / 3), of the tip over the traced ticks (the held
    ones without any): the figure the hand's `tremor_amplitude` and docs/operator.md give."""
    tip = _values(record, "tip/position")
    ticks = traced_ticks(record)
    if not ticks.size:
        ticks = _segment_ticks(record, lambda kind: kind == "hold")
    if tip is None or not ticks.size or not np.isfinite(tip[1]).all():
        return math.nan
    try:
        band = tremor_band(tip[1], record.tick_s)
    except ValueError:  # too few samples for the filter's padding
        return math.nan
    edge = round(TREMOR_EDGE_S / record.tick_s)
    inside = (tip[0] >= tip[0][0] + edge) & (tip[0] <= tip[0][-1] - edge)
    part = band[np.isin(tip[0], ticks) & inside]
    return float(np.sqrt(np.mean(part * part))) if len(part) else math.nan


# --- boundaries --------------------------------------------------------------------------------


def min_clearance(record: TrialRecord) -> float:
    clearance = _values(record, "controller/clearance")
    finite = _finite(clearance[1]) if clearance is not None else np.empty(0)
    return float(finite.min()) if finite.size else math.nan


def boundary_margin(record: TrialRecord) -> float:
    """The clearance (m) the session's anatomy boundaries keep (`phantom_boundary`'s `margin`;
    the smallest of several: only below it is a penetration certain); NaN without one."""
    controller = getattr(record.config, "controller", None)
    margins = [
        spec.params.get("margin", DEFAULT_MARGIN_M)
        for spec in getattr(controller, "constraints", ())
        if getattr(spec, "kind", None) == "phantom_boundary"
    ]
    return min(margins) if margins else math.nan


def overshoot(record: TrialRecord) -> float:
    """The intrusion into the margin the boundary keeps: max(0, margin - min clearance) (m), NaN
    without a `phantom_boundary` or without clearance. It is capped at the margin: the anatomy
    boundary's clearance is unsigned (the distance to the mesh, never negative), so a shaft
    that crossed the wall shows a small positive clearance and the metric cannot tell how far
    past the wall it went; at most it reads the whole margin (0.5 mm by default)."""
    lowest, margin = min_clearance(record), boundary_margin(record)
    return math.nan if math.isnan(lowest) or math.isnan(margin) else max(0.0, margin - lowest)


def _summary_metric(key: str) -> Callable[[TrialRecord], float]:
    def compute(record: TrialRecord) -> float:
        return _summary_number(record, key)

    compute.__name__ = key
    return compute


_TRACED = "over the traced part (the ticks whose `operator/segment` is a `trace_path` segment)"
_DEFINITIONS = (
    ("path_error_mean_m", "m", path_error_mean, f"mean of `task/path_distance` (tip to true path) {_TRACED}"),
    ("path_error_sd_m", "m", path_error_sd, f"sample SD (ddof 1) of `task/path_distance` {_TRACED}"),
    ("path_error_max_m", "m", path_error_max, f"largest `task/path_distance` {_TRACED}"),
    (
        "completion_s",
        "s",
        completion,
        "duration of the task: from the first tick of its first segment that is not a hold to the"
        " last tick of its last such segment, inclusive, x the tick (path tracing: the trace_path"
        " segment's duration); NaN when the run ended inside the task (not completed)",
    ),
    (
        "time_outside_tube_s",
        "s",
        time_outside_tube,
        f"ticks with `task/path_distance` > TUBE_RADIUS_M (1 mm) x the tick, {_TRACED}",
    ),
    ("peak_tissue_force_n", "N", peak_tissue_force, "largest |`tissue/force`| over the run"),
    (
        "time_above_limit_s",
        "s",
        time_above_limit,
        "ticks with |`tissue/force`| > the limit `scaling/force_limit` x the tick; NaN without a limit",
    ),
    ("tears", "1", _summary_metric("tears"), "the summary's `tears` (every tissue's); NaN: none can tear"),
    (
        "peeled_length_m",
        "m",
        peeled_length,
        "the summary's `peeled_length_m`: the unnamed membrane's peeled length at the end; NaN without",
    ),
    (
        "mean_peel_rate_m_s",
        "m/s",
        mean_peel_rate,
        "the peeled length (last - first of `tissue/peel` column 0) over the time the front moved:"
        " the ticks in which it advanced more than PEEL_MOVING_M (1 nm, 1 um/s) x the tick; NaN"
        " without a membrane or when the front never moved",
    ),
    (
        "tremor_rms_m",
        "m",
        tremor_rms,
        "RMS per axis sqrt(mean |x_bp|^2 / 3) of `tip/position` band-passed to 8-12 Hz (order-4 Butterworth,"
        " zero-phase sosfiltfilt over the whole run) over the traced part, or the held part (hold"
        " segments) when the script traces no path; the ticks within TREMOR_EDGE_S (0.25 s) of the"
        " run's start or end left out (the filter's edge transient)",
    ),
    (
        "min_clearance_m",
        "m",
        min_clearance,
        "smallest `controller/clearance` (shaft to anatomy); NaN without a boundary that measures it",
    ),
    (
        "overshoot_m",
        "m",
        overshoot,
        "the intrusion into the margin the anatomy boundary keeps: max(0, margin -"
        " min_clearance_m), the margin of the session's `phantom_boundary` (the smallest of"
        " several; 0.5 mm by default); NaN without one. Capped at the margin: the clearance is"
        " unsigned, so a shaft past the wall reads as inside the margin, not beyond it",
        "intrusion into the boundary's margin (capped at it)",
    ),
    (
        "controller_failures",
        "1",
        _summary_metric("controller_failures"),
        "the summary's `controller_failures`: controller cycles not optimal; NaN without a controller",
    ),
    (
        "safety_events",
        "1",
        _summary_metric("safety_events"),
        "the summary's `safety_events`: the supervisor's event onsets",
    ),
    # --- issue 16 part 3, guided peeling (teleop/study/metrics_peel.py; docs/study_strip_peel.md,
    # docs/study_circular_peel.md): a steering front's membrane (sims/membrane_steer.py)
    (
        "front_lateral_deviation_m",
        "m",
        metrics_peel.front_lateral_deviation,
        "the front's signed offset from the centreline (the line through its start along its"
        " initial heading) when its peeled length reaches PEEL_LENGTH_M (3 mm, interpolated), +"
        " toward the side of least resistance; NaN when not reached, isotropic, or without a steering front",
        "front's offset from the centreline, + toward the soft side",
    ),
    (
        "tip_lateral_deviation_m",
        "m",
        metrics_peel.tip_lateral_deviation,
        "the tip's signed offset from the front's centreline at the time the front's peeled length"
        " reaches PEEL_LENGTH_M (3 mm, interpolated), + toward the side of least resistance; NaN"
        " when not reached, isotropic, or without a steering front",
        "tip's offset from the centreline, + toward the soft side",
    ),
    (
        "time_to_peel_s",
        "s",
        metrics_peel.time_to_peel,
        "from the front's first advance to its peeled length reaching PEEL_LENGTH_M (3 mm); NaN"
        " when it does not, or without a steering front",
    ),
    (
        "outline_radius_sd_m",
        "m",
        metrics_peel.outline_radius_sd,
        "sample SD of the peeled edge's distance from the intended centre (the least-squares"
        " circle of the first trace_path), the edge sampled every 0.05 mm of peeled length",
        "radius SD of the peeled edge about the intended centre",
    ),
    (
        "outline_radius_sd_fit_m",
        "m",
        metrics_peel.outline_radius_sd_fit,
        "sample SD of the peeled edge's distance from its own least-squares circle's centre",
        "radius SD about the edge's own fitted circle",
    ),
    (
        "outline_radius_error_m",
        "m",
        metrics_peel.outline_radius_error,
        "the peeled edge's mean distance from the intended centre less the intended radius",
        "mean radius less the intended (< 0: inside)",
    ),
    (
        "steer_limited",
        "1",
        _summary_metric("steer_limited"),
        "the summary's `steer_limited`: the steps at which the steering front's heading bound (90"
        " degrees from its initial heading, sims/membrane_steer.py) cut its turn; NaN: no steering front",
    ),
    # issue 16, part 2: tissue force characterization (teleop/study/metrics_tissue.py)
    *TISSUE_DEFINITIONS,
    # Issue 16, part 1: suturing (teleop/study/metrics_suturing.py)
    *metrics_suturing.DEFINITIONS,
    # issue 16, part 4: the sinus boundary study (teleop/study/metrics_sinus.py)
    *SINUS_DEFINITIONS,
)
METRICS: dict[str, Metric] = {
    name: Metric(name, unit, doc, compute, *label) for name, unit, compute, doc, *label in _DEFINITIONS
}


def compute_metrics(names: Sequence[str], record: TrialRecord) -> dict[str, float]:
    """Each named metric of the trial (NaN where it has nothing to measure); an unknown name is a
    ValueError listing the known ones."""
    unknown = [name for name in names if name not in METRICS]
    if unknown:
        raise ValueError(f"unknown metric(s) {', '.join(unknown)}: expected one of {', '.join(METRICS)}")
    return {name: float(METRICS[name].compute(record)) for name in names}
