"""The characteristic curve of a force protocol (seed slide 95) and its toe, linear and failure
regions, found from the data (docs/study_tissue_characterization.md, "The region rule").

**The curve.** A dwell is one level of the session's first `force_steps` protocol (the ticks
whose `operator/segment` is that level's segment). Its point is the means, over the dwell's
measured part (its second half: the first SETTLE_FRACTION is its settling time), of
- the force: the sensed tip force `tip/force_sensed` along the protocol's direction d (N);
- the observed strain eps = d . (p - p_0) / L_0 of the tip `tip/position` p: its displacement
  along the pull from p_0 (the tip where the protocol began) over the flap's free length
  L_0 = |grasp - front| (the gauge length; the tip at start is the grasp). Before the front
  moves, with d along the flap, this is the flap's strain l / L - 1 (sims/membrane.py); once it
  peels it grows with the peeled length, as the tool's position shows it (slide 95: "a corrected
  position allows us to observe tissue strain"). It is the flap's strain only when the pull
  lies along the flap, d . e >= ALONG_FLAP with e = (grasp - front) / L_0 (from the config);
  otherwise the strain is NaN (the tip's displacement along d is not the flap's stretch), and
  with it every region.
A dwell the session's end cut (its last row is the trace's last tick before its dwell was
held) was not reached and is left out; one the protocol ended (travel or tear) is kept, not
full.
Its creep is the least-squares slope of eps against time over the measured part (1/s), its
drift the creep times the measured part's duration (the strain it gained there). A dwell is
*settled* when it held its whole dwell (the protocol did not end in it), the flap did not tear
by its end (`tissue/peel` tears), and |drift| <= SETTLED_DRIFT.

**The rule** (`regions`). The points are the origin (0, 0), the unloaded flap, then the settled
dwells up to the first unsettled one. Between consecutive points j - 1 and j the incremental
stiffness is k_j = dF / d eps (N per unit strain).
- *Linear*: among the windows of MIN_LINEAR consecutive increments whose every k_j lies within
  LINEAR_TOLERANCE of the window's median, the one of the highest median stiffness (the later
  on a tie): the toe's stiffness rises to the line's and failure's falls from it, so the
  stiffest window lies in the linear region even where a long, flat toe makes a longer run
  (the longest run would pick it). The run is that window grown to the longest run within
  LINEAR_TOLERANCE of its median that holds it (the later on a tie); its points are the linear
  region and its stiffness is the least-squares slope of F against eps through them.
- *Toe*: the points before the run's first point (where the stiffness still rises).
- *Failure*: every dwell after the run's last point: softer (the front starting to peel) or
  not settled (the strain does not settle at constant force: the front peels, or the flap tore).
The toe/linear breakpoint is the run's first point (none when that is the origin: no toe), the
linear/failure breakpoint its last point (none when no dwell lies beyond it: failure never
reached).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

SETTLE_FRACTION = 0.5  # of a dwell: its settling time (the loop settles in about 1 s of 10)
# strain over the measured part: a settled 10 s dwell's drifts by at most 0.0035 (the sensor's
# noise through the admittance; 0.006 over a 4 s dwell's 2 s), the front peeling just above its
# threshold by 0.05 (1e-2 / s over 5 s)
SETTLED_DRIFT = 0.01
LINEAR_TOLERANCE = 0.15  # the linear region's increments within 15 % of its median stiffness
MIN_LINEAR = 2  # increments (3 points) make a linear region
ALONG_FLAP = 0.99  # d . e: the pull within 8 degrees of the flap (its strain then within 1 %)


@dataclass(frozen=True)
class Dwell:
    """One level's point: `level` (N, asked), `force` (N, measured mean along d), `strain`
    (mean observed strain), `creep` (1/s), `settled`."""

    level: float
    force: float
    strain: float
    creep: float
    settled: bool


@dataclass(frozen=True)
class Regions:
    """The labels of the dwells (`toe`, `linear`, `failure`, in dwell order), the linear run's
    point indices (`first`, `last`: 0 is the origin, i the i-th dwell; None: no linear region),
    and its `stiffness` (N per unit strain; NaN without one)."""

    labels: tuple[str, ...]
    first: int | None
    last: int | None
    stiffness: float

    def breakpoint(self, which: str, dwells: list[Dwell]) -> tuple[float, float]:
        """(force N, strain) of the `toe_linear` or `linear_failure` breakpoint; NaNs where the
        trial does not reach it."""
        if self.first is None:
            return math.nan, math.nan
        if which == "toe_linear":
            index = self.first if self.first > 0 else None
        else:
            index = self.last if "failure" in self.labels else None
        if index is None:
            return math.nan, math.nan
        dwell = dwells[index - 1]
        return dwell.force, dwell.strain


def _within(stiffness: list[float], a: int, b: int) -> bool:
    """Whether the increments a..b (inclusive) are positive, finite and within LINEAR_TOLERANCE
    of their median."""
    run = stiffness[a : b + 1]
    if not all(k > 0.0 and math.isfinite(k) for k in run):
        return False
    median = float(np.median(run))
    return min(run) >= (1 - LINEAR_TOLERANCE) * median and max(run) <= (1 + LINEAR_TOLERANCE) * median


def _linear_run(stiffness: list[float]) -> tuple[int, int] | None:
    """(a, b), the increments a..b (inclusive) of the linear run: the stiffest window of
    MIN_LINEAR increments within LINEAR_TOLERANCE of its median (the later on a tie), grown to
    the longest run within the tolerance that holds it (the later on a tie); None without one."""
    windows = [
        (float(np.median(stiffness[a : a + MIN_LINEAR])), a)
        for a in range(len(stiffness) - MIN_LINEAR + 1)
        if _within(stiffness, a, a + MIN_LINEAR - 1)
    ]
    if not windows:
        return None
    _, wa = max(windows)
    wb = wa + MIN_LINEAR - 1
    best = (wa, wb)
    for a in range(wa + 1):
        run: list[float] = []
        for b in range(a, len(stiffness)):
            if not stiffness[b] > 0.0 or not math.isfinite(stiffness[b]):
                break
            bisect.insort(run, stiffness[b])
            middle = len(run) // 2
            median = run[middle] if len(run) % 2 else 0.5 * (run[middle - 1] + run[middle])
            if run[0] < (1 - LINEAR_TOLERANCE) * median or run[-1] > (1 + LINEAR_TOLERANCE) * median:
                break
            if b >= wb and b - a >= best[1] - best[0]:
                best = (a, b)
    return best


def regions(dwells: list[Dwell]) -> Regions:
    """The rule of the module docstring over `dwells` (in protocol order, rising levels)."""
    settled = 0
    while settled < len(dwells) and dwells[settled].settled:
        settled += 1
    force = np.r_[0.0, [d.force for d in dwells[:settled]]]
    strain = np.r_[0.0, [d.strain for d in dwells[:settled]]]
    with np.errstate(divide="ignore", invalid="ignore"):
        stiffness = (np.diff(force) / np.diff(strain)).tolist()
    run = _linear_run(stiffness)
    if run is None:
        labels = tuple("toe" if i < settled else "failure" for i in range(len(dwells)))
        return Regions(labels, None, None, math.nan)
    first, last = run[0], run[1] + 1  # point indices: increment j joins points j and j + 1
    labels = tuple(
        "toe" if i + 1 < first else "linear" if i + 1 <= last else "failure" for i in range(len(dwells))
    )
    slope = float(np.polyfit(strain[first : last + 1], force[first : last + 1], 1)[0])
    return Regions(labels, first, last, slope)
