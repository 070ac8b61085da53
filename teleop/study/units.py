"""How a metric is shown: its SI value (teleop/study/metrics.py) scaled to a readable unit (mm for
lengths, um for a length whose values are all below 0.1 mm and for the tremor, mN for forces),
and numbers written to 4 significant digits. The unit is chosen per metric over all its finite
values in the study, so that a metric's tables and plots share one unit."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from teleop.study.metrics import METRICS

# SI unit -> (shown unit, factor from SI)
SHOWN = {"m": ("mm", 1e3), "N": ("mN", 1e3), "m/s": ("mm/s", 1e3), "s": ("s", 1.0), "1": ("", 1.0)}
# metrics whose values are far below the unit of their kind (tremor: tens of um)
OWN = {"tremor_rms_m": ("um", 1e6)}
SMALL_LENGTH_M = 1e-4  # m: a length metric whose every finite |value| is below 0.1 mm is shown in um
MICRO = ("um", 1e6)


@dataclass(frozen=True)
class Shown:
    """A metric's shown unit ("" for a count) and the factor from its SI value."""

    unit: str
    factor: float

    def label(self, name: str) -> str:
        """`name [unit]`, or `name` for a count."""
        return f"{name} [{self.unit}]" if self.unit else name


def shown(metric: str, values: Iterable[float] = ()) -> Shown:
    """The display of a metric (a name not registered is shown as it is): a length in um when
    `values` (its values in SI, NaN ignored) has a finite one and all are below SMALL_LENGTH_M
    in magnitude (0.0002 mm reads 0.2 um), else in mm."""
    if metric in OWN:
        return Shown(*OWN[metric])
    unit = METRICS[metric].unit if metric in METRICS else "1"
    finite = [abs(float(v)) for v in values if v is not None and math.isfinite(float(v))]
    if unit == "m" and finite and max(finite) < SMALL_LENGTH_M:
        return Shown(*MICRO)
    return Shown(*SHOWN[unit])


def shown_in_rows(metric: str, rows: Sequence[Mapping]) -> Shown:
    """The display of a metric over the values of the study's ok rows."""
    return shown(metric, (row.get(metric) for row in rows if row["status"] == "ok"))


def shown_in_summaries(metric: str, summaries: Mapping[str, Mapping]) -> Shown:
    """The display of a metric over its summaries' means and CI bounds (when the rows are not at
    hand: the same unit as `shown_in_rows` unless a trial's value alone crosses 0.1 mm)."""
    figures = [
        value
        for by_metric in summaries.values()
        if metric in by_metric
        for value in (by_metric[metric].mean, by_metric[metric].ci_low, by_metric[metric].ci_high)
    ]
    return shown(metric, figures)


def number(value: float) -> str:
    """4 significant digits; a non-finite value is '-'."""
    return f"{value:.4g}" if math.isfinite(value) else "-"


def mean_sd(mean: float, sd: float, factor: float = 1.0) -> str:
    """'mean ± sd' scaled by `factor` ('mean' alone without an SD)."""
    if not math.isfinite(sd):
        return number(mean * factor)
    return f"{number(mean * factor)} ± {number(sd * factor)}"
