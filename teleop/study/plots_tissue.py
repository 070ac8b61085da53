"""The `tissue_curve` plot kind (issue 16, part 2; seed slide 95): each kept trace's
characteristic curve, force against observed strain per dwell, with its toe, linear and failure
regions as the data give them (teleop/study/tissue_curve.py: shaded spans of strain, named, and
the points marked by region; the linear fit drawn). A panel per level of the spec's `x` factor
(columns) and `facet` factor (rows); within a panel one curve per kept trace (colour by the
`hue` factor's level, else by condition), the regions shaded for the panel's first curve. The
panel's title gives the spec's `metric` of its first curve.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only
import matplotlib.pyplot as plt
import numpy as np

from teleop.session.config import TICK_S, load_session_document
from teleop.study.metrics_tissue import curve
from teleop.study.tissue_curve import Dwell, Regions, regions
from teleop.trace import read_trace

DPI = 120
_SPANS = {"toe": "#4c9f70", "linear": "#4a78c2", "failure": "#d0473d"}
_MARKERS = {"toe": "o", "linear": "s", "failure": "X"}


def _levels(study, factor: str | None) -> list[str | None]:
    if factor is None:
        return [None]
    found: list[str | None] = []
    for condition in study.conditions:
        level = condition.levels.get(factor)
        if level not in found:
            found.append(level)
    return found


def _curve_of(study, row: Mapping) -> tuple[list[Dwell], Regions]:
    """The row's kept trace's dwells and regions, its session config resolved as the trial's."""
    condition = study.condition(row["condition"])
    config = load_session_document(study.document(condition, row["subject"]), condition.base, admit=False)
    dwells = curve(read_trace(row["trace"]), config, TICK_S)
    return dwells, regions(dwells)


def _shade(axis, dwells: list[Dwell], found: Regions) -> None:
    """The regions' strain spans, named at the top of the panel."""
    strains = [0.0] + [d.strain for d in dwells]
    first = 0.0 if found.first is None else strains[found.first]
    last = strains[found.last] if found.last is not None else max(strains)
    spans = {"toe": (0.0, first), "linear": (first, last), "failure": (last, max(strains))}
    present = set(found.labels) | ({"linear"} if found.first is not None else set())
    heights = {"toe": 0.97, "linear": 0.88, "failure": 0.97}  # staggered: a narrow span's name
    for name, (low, high) in spans.items():
        if name in present and high > low:
            axis.axvspan(low, high, color=_SPANS[name], alpha=0.12, lw=0)
            axis.text(
                (low + high) / 2,
                heights[name],
                name,
                transform=axis.get_xaxis_transform(),
                ha="center",
                va="top",
                color=_SPANS[name],
                fontsize=9,
                fontweight="bold",
            )


def _draw(axis, dwells: list[Dwell], found: Regions, colour, label: str) -> None:
    """A curve: its points by region, the line through them, the linear fit over its region."""
    strain = np.array([0.0] + [d.strain for d in dwells])
    force = np.array([0.0] + [d.force for d in dwells]) * 1e3
    axis.plot(strain, force, "-", color=colour, lw=1.0, alpha=0.7, label=label)
    for name in _MARKERS:
        picked = [i + 1 for i, region in enumerate(found.labels) if region == name]
        axis.plot(
            strain[picked],
            force[picked],
            _MARKERS[name],
            color=colour,
            ms=6,
            mfc="white" if name == "failure" else colour,
        )
    if found.first is not None:
        ends = strain[[found.first, found.last]]
        mean_f, mean_e = (
            force[found.first : found.last + 1].mean(),
            strain[found.first : found.last + 1].mean(),
        )
        axis.plot(ends, mean_f + found.stiffness * 1e3 * (ends - mean_e), "--", color=colour, lw=1.5)


def tissue_curve_plot(study, rows: Sequence[Mapping], spec, path: Path) -> Path:
    """The `tissue_curve` PNG (module docstring) at `path`."""
    columns, facets, hues = _levels(study, spec.x), _levels(study, spec.facet), _levels(study, spec.hue)
    kept = [row for row in rows if row["status"] == "ok" and row.get("trace")]
    figure, axes = plt.subplots(
        len(facets),
        len(columns),
        figsize=(4.2 * len(columns), 3.6 * len(facets)),
        squeeze=False,
        sharex=True,
        sharey=True,
    )
    colours = plt.get_cmap("tab10")
    for r, facet in enumerate(facets):
        for c, column in enumerate(columns):
            axis = axes[r][c]
            cell = [
                row
                for row in kept
                if row.get(spec.x) == column and (facet is None or row.get(spec.facet) == facet)
            ]
            for n, row in enumerate(cell):
                dwells, found = _curve_of(study, row)
                key = row.get(spec.hue) if spec.hue else row["condition"]
                colour = colours((hues.index(key) if spec.hue else n) % 10)
                if n == 0:
                    _shade(axis, dwells, found)
                    value = row.get(spec.metric)
                    shown = (
                        "NaN" if value is None or not math.isfinite(float(value)) else f"{float(value):.4g}"
                    )
                    title = f"{spec.x} = {column}" + (
                        f", {spec.facet} = {facet}" if facet is not None else ""
                    )
                    axis.set_title(f"{title}\n{spec.metric} = {shown}", fontsize=10)
                _draw(axis, dwells, found, colour, f"{spec.hue} = {key}" if spec.hue else str(key))
            if not cell:
                axis.text(
                    0.5,
                    0.5,
                    "no kept trace",
                    transform=axis.transAxes,
                    ha="center",
                    va="center",
                    color="0.35",
                )
            axis.grid(alpha=0.3)
            if axis.get_legend_handles_labels()[0]:
                axis.legend(fontsize=8, loc="lower right")
            if r == len(facets) - 1:
                axis.set_xlabel("observed strain (tip displacement along the pull / L0)")
            if c == 0:
                axis.set_ylabel("tip force along the pull [mN]")
    figure.suptitle(f"{study.name}: characteristic curves (o toe, s linear, X failure; dashed: linear fit)")
    from teleop.study.plots import save_figure  # here: plots.py imports this module

    return save_figure(figure, path)
