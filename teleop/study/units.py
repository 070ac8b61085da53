"""How a metric is shown: its SI value (teleop/study/metrics.py) scaled to a readable unit (mm for
lengths, mN for forces, um for the tremor), and numbers written to 4 significant digits."""

from __future__ import annotations

import math
from dataclasses import dataclass

from teleop.study.metrics import METRICS

# SI unit -> (shown unit, factor from SI)
SHOWN = {"m": ("mm", 1e3), "N": ("mN", 1e3), "m/s": ("mm/s", 1e3), "s": ("s", 1.0), "1": ("", 1.0)}
# metrics whose values are far below the unit of their kind (tremor: tens of um)
OWN = {"tremor_rms_m": ("um", 1e6)}


@dataclass(frozen=True)
class Shown:
    """A metric's shown unit ("" for a count) and the factor from its SI value."""

    unit: str
    factor: float

    def label(self, name: str) -> str:
        """`name [unit]`, or `name` for a count."""
        return f"{name} [{self.unit}]" if self.unit else name


def shown(metric: str) -> Shown:
    """The display of a metric (a name not registered is shown as it is)."""
    if metric in OWN:
        return Shown(*OWN[metric])
    unit = METRICS[metric].unit if metric in METRICS else "1"
    return Shown(*SHOWN[unit])


def number(value: float) -> str:
    """4 significant digits; a non-finite value is '-'."""
    return f"{value:.4g}" if math.isfinite(value) else "-"


def mean_sd(mean: float, sd: float, factor: float = 1.0) -> str:
    """'mean ± sd' scaled by `factor` ('mean' alone without an SD)."""
    if not math.isfinite(sd):
        return number(mean * factor)
    return f"{number(mean * factor)} ± {number(sd * factor)}"
