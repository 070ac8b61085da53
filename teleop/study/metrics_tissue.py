"""Tissue characterization metrics (issue 16, part 2; seed slide 95): the breakpoints and the
linear stiffness of a force protocol's characteristic curve (teleop/study/tissue_curve.py has the
curve and the region rule; docs/study_tissue_characterization.md the definitions). Each is NaN
when the trial does not reach the region, or has no force protocol.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from sims.config import MembraneSpec
from teleop.study.record import TrialRecord
from teleop.study.tissue_curve import ALONG_FLAP, SETTLE_FRACTION, SETTLED_DRIFT, Dwell, Regions, regions


def _protocol(config) -> tuple[int, object] | None:
    """(the index of its first segment, the step) of the script's first `force_steps`."""
    first = 0
    for step in config.script.steps:
        if step.kind == "force_steps":
            return first, step
        first += step.segment_count
    return None


def _gauge(config, start: np.ndarray, direction: np.ndarray) -> float:
    """L_0 (m): the first membrane's free length, from its grasp (the tip at start) to its front;
    NaN without one, or when the pull `direction` does not lie along it (d . e < ALONG_FLAP)."""
    for spec in config.sim.tissues:
        if isinstance(spec, MembraneSpec):
            grasp = start if spec.grasp is None else spec.grasp
            span = np.asarray(grasp, dtype=float) - spec.path.start
            length = float(np.linalg.norm(span))
            along = float(direction @ span) / length if length > 0.0 else math.nan
            return length if along >= ALONG_FLAP else math.nan
    return math.nan


def _dwell(
    level: float,
    ticks: np.ndarray,
    strain: np.ndarray,
    force: np.ndarray,
    full: bool,
    torn: bool,
    tick_s: float,
) -> Dwell:
    """One level's point over its measured part (the last 1 - SETTLE_FRACTION of its ticks)."""
    part = slice(int(len(ticks) * SETTLE_FRACTION), None)
    time, eps = ticks[part] * tick_s, strain[part]
    creep = float(np.polyfit(time, eps, 1)[0]) if len(time) > 1 else math.nan
    settled = bool(full and not torn and abs(creep) * (time[-1] - time[0]) <= SETTLED_DRIFT)
    return Dwell(level, float(force[part].mean()), float(eps.mean()), creep, settled)


def curve(channels: Mapping, config, tick_s: float) -> list[Dwell]:
    """The dwells of the session's first force protocol that the trial reached (empty without
    one): `channels` as `read_trace` gives them, `config` the trial's session config."""
    found = _protocol(config)
    if found is None or "operator/segment" not in channels:
        return []
    first, step = found
    ticks, segment = (np.asarray(v) for v in channels["operator/segment"])
    segment = segment.reshape(len(ticks))
    position = np.asarray(channels["tip/position"][1], dtype=float).reshape(len(ticks), 3)
    sensed = np.asarray(channels["tip/force_sensed"][1], dtype=float).reshape(len(ticks), 3)
    peel = channels.get("tissue/peel")  # no membrane's channel: no tears
    tears = (
        np.zeros(len(ticks))
        if peel is None
        else np.asarray(peel[1], dtype=float).reshape(len(ticks), -1)[:, 3]
    )
    direction = np.asarray(step.vector, dtype=float)
    in_protocol = (segment >= first) & (segment < first + len(step.levels))
    if not in_protocol.any():
        return []
    start = position[np.argmax(in_protocol)]
    strain = (position - start) @ direction / _gauge(config, position[0], direction)
    along = sensed @ direction
    dwells = []
    for i, level in enumerate(step.levels):
        rows = np.flatnonzero(segment == first + i)
        full = rows.size >= round(step.duration / tick_s)
        if rows.size < 2 or (not full and rows[-1] == len(ticks) - 1):
            break  # not reached (the protocol ended before it, or the session's end cut it)
        torn = bool(tears[rows[-1]] > tears[0])
        dwells.append(_dwell(level, ticks[rows], strain[rows], along[rows], full, torn, tick_s))
    return dwells


def _regions(record: TrialRecord) -> tuple[list[Dwell], Regions]:
    dwells = curve(record.channels, record.config, record.tick_s)
    return dwells, regions(dwells)


def _breakpoint(which: str, column: int):
    def compute(record: TrialRecord) -> float:
        dwells, found = _regions(record)
        return found.breakpoint(which, dwells)[column]

    return compute


def linear_stiffness(record: TrialRecord) -> float:
    return _regions(record)[1].stiffness


toe_linear_force = _breakpoint("toe_linear", 0)
toe_linear_strain = _breakpoint("toe_linear", 1)
linear_failure_force = _breakpoint("linear_failure", 0)
linear_failure_strain = _breakpoint("linear_failure", 1)

_CURVE = (
    "of the force protocol's characteristic curve (docs/study_tissue_characterization.md: each"
    " dwell's mean sensed tip force along the pull against its mean observed strain, over the"
    " dwell's second half; regions by the incremental-stiffness rule)"
)
DEFINITIONS = (
    (
        "toe_linear_force_n",
        "N",
        toe_linear_force,
        f"force at the toe/linear breakpoint (the linear region's first dwell) {_CURVE}; NaN without a toe",
    ),
    ("toe_linear_strain", "1", toe_linear_strain, f"observed strain at the toe/linear breakpoint {_CURVE}"),
    (
        "linear_failure_force_n",
        "N",
        linear_failure_force,
        f"force at the linear/failure breakpoint (the linear region's last dwell) {_CURVE}; NaN when no"
        " dwell lies beyond it (failure not reached)",
    ),
    (
        "linear_failure_strain",
        "1",
        linear_failure_strain,
        f"observed strain at the linear/failure breakpoint {_CURVE}",
    ),
    (
        "linear_stiffness_n",
        "N",
        linear_stiffness,
        f"least-squares slope of force against strain over the linear region (N per unit strain) {_CURVE};"
        " NaN without one",
    ),
)
