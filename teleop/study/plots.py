"""A study's PNGs (matplotlib, Agg): a box plot with the trials as points per metric across the
conditions, and the study's own plots (`plots:` in the study file): `rate`, the share of trials
whose metric is above 0 (a tear rate) per cell, bars over `x` grouped by `hue`, a panel per
level of `facet`; `line`, the mean and its 95 % t interval against a factor whose level names are
numbers, a line per level of `hue`. The factors not named are pooled. Only ok trials with a
finite value count; values are shown in the units of teleop/study/units.py."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt
import numpy as np

from teleop.study.metrics import METRICS
from teleop.study.plots_peel import outline_plot
from teleop.study.plots_tissue import tissue_curve_plot
from teleop.study.stats import summary_over, unit_of
from teleop.study.units import shown_in_rows

STYLE = {
    "font.size": 11,
    "axes.titlesize": 12,
    "axes.labelsize": 11,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "legend.fontsize": 10,
    "figure.titlesize": 13,
}
DPI = 120


def factor_levels(study, factor: str) -> list[str]:
    """The level names of a factor in the order the study's conditions give them."""
    levels: list[str] = []
    for condition in study.conditions:
        level = condition.levels.get(factor)
        if level is not None and level not in levels:
            levels.append(level)
    return levels


def matching(rows: Sequence[Mapping], where: Mapping[str, str | None]) -> list[Mapping]:
    """The ok rows whose columns match `where` (None: any)."""
    return [
        row
        for row in rows
        if row["status"] == "ok" and all(v is None or row.get(k) == v for k, v in where.items())
    ]


def values(rows: Sequence[Mapping], metric: str, where: Mapping[str, str | None]) -> np.ndarray:
    """The finite values of `metric` of the ok rows whose columns match `where` (None: any)."""
    found = (row.get(metric) for row in matching(rows, where))
    return np.asarray([v for v in found if v is not None and np.isfinite(float(v))], dtype=float)


def axis_label(metric: str, show) -> str:
    """`metric [unit]`, with the metric's short label (teleop/study/metrics.py) below it."""
    label = METRICS[metric].label if metric in METRICS else ""
    return show.label(metric) + (f"\n{label}" if label else "")


def legend(axis, **where) -> None:
    """The axis's legend, only when it has labelled artists (matplotlib warns "No artists with
    labels" otherwise: an all-error plot has none)."""
    if axis.get_legend_handles_labels()[0]:
        axis.legend(**where)


def note_empty(axis, rows: Sequence[Mapping]) -> None:
    """Say in the axis why it is empty: no finished trial, or none with a value."""
    text = "no values (every finished trial NaN)" if any(r["status"] == "ok" for r in rows) else ""
    axis.text(
        0.5,
        0.5,
        text or "no finished trials",
        transform=axis.transAxes,
        ha="center",
        va="center",
        color="0.35",
    )


def save_figure(figure, path: Path) -> Path:
    try:
        figure.tight_layout()
        figure.savefig(path, dpi=DPI)
    finally:
        plt.close(figure)
    return path


def _condition_ticks(axis, study) -> None:
    """The conditions under the x axis: with factors, each condition's levels one above the other
    (the factors named in the axis label), else their names (slanted when there are many)."""
    if study.factors:
        labels = ["\n".join(c.levels.get(f, "") for f in study.factors) for c in study.conditions]
        axis.set_xticks(range(len(labels)), labels)
        axis.set_xlabel(" / ".join(study.factors) + " (top to bottom)")
        return
    names = [condition.name for condition in study.conditions]
    axis.set_xticks(
        range(len(names)),
        names,
        rotation=30 if len(names) > 4 else 0,
        ha="right" if len(names) > 4 else "center",
    )


def metric_plot(study, rows: Sequence[Mapping], metric: str, path: Path) -> Path:
    """A box per condition and its trials as points (spread sideways so they do not overlap)."""
    names = [condition.name for condition in study.conditions]
    show = shown_in_rows(metric, rows)
    data = [values(rows, metric, {"condition": name}) * show.factor for name in names]
    with plt.rc_context(STYLE):
        # inches per condition: room for its longest level name under it (a 10 pt character is
        # about 0.08 in), so that "boundary" beside "boundary" does not overlap
        longest = max((len(c.levels.get(f, "")) for c in study.conditions for f in study.factors), default=0)
        figure, axis = plt.subplots(figsize=(max(6.0, max(0.45, 0.09 * longest) * len(names) + 2.5), 4.8))
        filled = [i for i, d in enumerate(data) if d.size]
        if filled:
            axis.boxplot([data[i] for i in filled], positions=filled, widths=0.5, showfliers=False)
        for i, d in enumerate(data):
            spread = ((np.arange(d.size) % 7) - 3) * 0.05
            axis.plot(i + spread, d, "o", color="tab:blue", alpha=0.6, ms=4)
        if not filled:
            note_empty(axis, rows)
        _condition_ticks(axis, study)
        axis.set_xlim(-0.6, len(names) - 0.4)
        axis.set(ylabel=axis_label(metric, show), title=f"{metric} per condition ({study.name})")
        axis.grid(axis="y", alpha=0.3)
    return save_figure(figure, path)


def _cell(spec, x: str, hue: str | None, facet: str | None) -> dict[str, str | None]:
    """The columns of one cell of a plot: its x level, and its hue's and facet's when it has them."""
    cell: dict[str, str | None] = {spec.x: x}
    if spec.hue:
        cell[spec.hue] = hue
    if spec.facet:
        cell[spec.facet] = facet
    return cell


def _facets(study, spec) -> list[str | None]:
    return factor_levels(study, spec.facet) if spec.facet else [None]


def rate_plot(study, rows: Sequence[Mapping], spec, path: Path) -> Path:
    """Bars of the share of trials with the metric > 0 per cell, labelled k/n."""
    xs, facets = factor_levels(study, spec.x), _facets(study, spec)
    hues = factor_levels(study, spec.hue) if spec.hue else [None]
    width = 0.8 / len(hues)
    with plt.rc_context(STYLE):
        figure, axes = plt.subplots(
            1,
            len(facets),
            figsize=(len(facets) * max(4.0, 0.9 * len(xs) * len(hues) + 1.5), 4.6),
            sharey=True,
        )
        labelled: set[str] = set()  # the hues in the legend: each at its first bar, in any panel
        for axis, facet in zip(np.atleast_1d(axes), facets, strict=True):
            for j, hue in enumerate(hues):
                for i, x in enumerate(xs):
                    found = values(rows, spec.metric, _cell(spec, x, hue, facet))
                    if not found.size:
                        continue
                    share, at = float(np.mean(found > 0.0)), i + (j - (len(hues) - 1) / 2) * width
                    label = f"{spec.hue} = {hue}" if spec.hue and hue not in labelled else None
                    labelled |= {hue} if spec.hue else set()
                    axis.bar(at, share * 100.0, width * 0.95, color=f"C{j}", label=label)
                    axis.annotate(
                        f"{int(np.sum(found > 0.0))}/{found.size}",
                        (at, share * 100.0),
                        xytext=(0, 2),
                        textcoords="offset points",
                        ha="center",
                        fontsize=8,
                    )
            if not axis.patches:
                note_empty(axis, rows)
            axis.set_xticks(range(len(xs)), xs)
            axis.set(
                xlabel=spec.x, ylim=(0.0, 112.0), title=f"{spec.facet} = {facet}" if spec.facet else None
            )
            axis.grid(axis="y", alpha=0.3)
        np.atleast_1d(axes)[0].set_ylabel("share of trials [%]")
        handles = [h for axis in np.atleast_1d(axes) for h in axis.get_legend_handles_labels()[0]]
        if handles:  # none in an all-error plot
            np.atleast_1d(axes)[-1].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        figure.suptitle(f"share of trials with {spec.metric} > 0 ({study.name})")
    return save_figure(figure, path)


def _numeric(study, factor: str) -> list[tuple[float, str]]:
    """A factor's levels as (number, name), sorted; a name that is not a number is a ValueError."""
    levels = []
    for name in factor_levels(study, factor):
        try:
            levels.append((float(name), name))
        except ValueError:
            raise ValueError(
                f"study {study.file}: plot x {factor!r}: level {name!r} is not a number"
            ) from None
    return sorted(levels)


def line_plot(study, rows: Sequence[Mapping], spec, path: Path) -> Path:
    """The mean and its 95 % t interval (error bars) against the x factor's numbers."""
    xs, facets, show = _numeric(study, spec.x), _facets(study, spec), shown_in_rows(spec.metric, rows)
    unit = unit_of(rows)  # the CI over the subjects' means when there are several (stats.py)
    hues = factor_levels(study, spec.hue) if spec.hue else [None]
    with plt.rc_context(STYLE):
        figure, axes = plt.subplots(1, len(facets), figsize=(6.5 * len(facets), 4.6), sharey=True)
        for axis, facet in zip(np.atleast_1d(axes), facets, strict=True):
            for j, hue in enumerate(hues):
                points = []
                for number, name in xs:
                    cell = matching(rows, _cell(spec, name, hue, facet))
                    summary = summary_over(cell, spec.metric, unit)
                    if summary.n:  # the bars from ci_low to ci_high (none without a CI)
                        low, high = np.nan_to_num(
                            [summary.mean - summary.ci_low, summary.ci_high - summary.mean]
                        )
                        scaled = np.array([summary.mean, max(low, 0.0), max(high, 0.0)]) * show.factor
                        points.append((number, *scaled))
                if points:
                    x, mean, low, high = np.array(points).T
                    label = f"{spec.hue} = {hue}" if spec.hue else "mean, 95 % CI"
                    axis.errorbar(
                        x, mean, yerr=(low, high), marker="o", capsize=4, color=f"C{j}", label=label
                    )
            numbers = [number for number, _ in xs]
            if numbers and min(numbers) > 0.0 and max(numbers) / min(numbers) >= 10.0:
                axis.set_xscale("log")
            axis.set_xticks(numbers, [name for _, name in xs])
            axis.minorticks_off()
            axis.set(xlabel=spec.x, title=f"{spec.facet} = {facet}" if spec.facet else None)
            axis.grid(alpha=0.3)
            if not axis.lines:
                note_empty(axis, rows)
            legend(axis)
        np.atleast_1d(axes)[0].set_ylabel(axis_label(spec.metric, show))
        figure.suptitle(f"{spec.metric} against {spec.x}: mean and 95 % CI ({study.name})")
    return save_figure(figure, path)


PLOTS = {
    "rate": rate_plot,
    "line": line_plot,
    "outline": outline_plot,  # issue 16 part 3
    "tissue_curve": tissue_curve_plot,  # issue 16 part 2
}


def write_plots(out: Path, study, rows: Sequence[Mapping]) -> list[Path]:
    """out/<metric>.png for every metric of the study, then out/plot<i>_<kind>_<metric>.png for
    each of its `plots`; the files written."""
    files = [metric_plot(study, rows, metric, out / f"{metric}.png") for metric in study.metrics]
    for index, spec in enumerate(study.plots, start=1):
        if spec.kind not in PLOTS:
            raise ValueError(
                f"study {study.file}: plot kind {spec.kind!r}: expected one of {', '.join(PLOTS)}"
            )
        files.append(PLOTS[spec.kind](study, rows, spec, out / f"plot{index}_{spec.kind}_{spec.metric}.png"))
    return files
