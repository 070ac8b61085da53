"""A study's report: DIR/report.md with the per-condition table of every metric (mean ± SD and
the 95 % t interval, in the units of teleop/study/units.py), the paired comparisons, the seed's
table beside ours row for row when the study file gives one (cited by slide), the failed trials
and the plots (teleop/study/plots.py); `main_table`, the table the terminal prints."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

from teleop.study.metrics import METRICS
from teleop.study.results import atomic_write_text
from teleop.study.stats import Comparison, MetricSummary
from teleop.study.units import Shown, mean_sd, number, shown_in_rows, shown_in_summaries

Summaries = Mapping[str, Mapping[str, MetricSummary]]


def _table(header: Sequence[str], lines: Sequence[Sequence[str]]) -> list[str]:
    """A markdown table."""
    rows = [header, ["---"] * len(header), *lines]
    return ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]


def _interval(low: float, high: float, factor: float) -> str:
    if not (math.isfinite(low) and math.isfinite(high)):
        return "-"
    return f"[{number(low * factor)}, {number(high * factor)}]"


def units_text(count: int, unit: str, what: str) -> str:
    """What a CI or a test is over: "5 subjects' means" (unit "subject"), "25 trials"."""
    if unit == "subject":
        return f"{count} subject{'' if count == 1 else 's'}' {what}"
    return f"{count} trial{'' if count == 1 else 's'}"


def condition_tables(study, summaries: Summaries, units: Mapping[str, Shown]) -> list[str]:
    """A table per metric: a row per condition (its factor levels), n, mean ± SD, the 95 % CI."""
    lines = ["## Per condition", "", "n, mean ± SD (sample SD, ddof 1) over the trials that ran (status ok)"]
    lines += ["and had a value; the 95 % t interval of the mean over the units its column names: the"]
    lines += ["subjects' means when the study has several subjects (one subject's trials are not"]
    lines += ["independent), else the trials (docs/study_metrics.md).", ""]
    for metric in study.metrics:
        show = units[metric]
        unit = f" ({show.unit})" if show.unit else ""
        doc = METRICS[metric].doc if metric in METRICS else ""
        lines += [f"### {metric}{unit}", "", doc, ""]
        header = ["condition", *study.factors, "n", f"mean ± SD{unit}", f"95 % CI{unit}", "CI over"]
        body = []
        for condition in study.conditions:
            summary = summaries[condition.name][metric]
            levels = [condition.levels.get(factor, "") for factor in study.factors]
            body.append(
                [
                    condition.name,
                    *levels,
                    summary.n,
                    mean_sd(summary.mean, summary.sd, show.factor),
                    _interval(summary.ci_low, summary.ci_high, show.factor),
                    units_text(summary.n_units, summary.ci_unit, "means"),
                ]
            )
        lines += [*_table(header, body), ""]
    return lines


def comparison_table(comparisons: Sequence[Comparison], units: Mapping[str, Shown]) -> list[str]:
    """The paired differences b - a, their CI, the Wilcoxon p and d_z."""
    if not comparisons:
        return []
    lines = ["## Comparisons", "", "Trials paired on (subject, seed); the difference is b - a. The mean"]
    lines += ["difference, its 95 % t interval, the Wilcoxon signed-rank p (two-sided; - with fewer than 2"]
    lines += ["nonzero) and d_z (mean / SD) are over the units the column `over` names: each subject's"]
    lines += ["mean difference when the study has several subjects (one subject's trials are not"]
    lines += ["independent), else each pair of trials.", ""]
    body = []
    for c in comparisons:
        show = units[c.metric]
        unit = f" {show.unit}" if show.unit else ""
        body.append(
            [
                f"{c.b} - {c.a}",
                c.metric,
                c.n_pairs,
                units_text(c.n_units, c.unit, "mean differences"),
                f"{number(c.mean_diff * show.factor)}{unit}",
                _interval(c.ci_low, c.ci_high, show.factor),
                number(c.wilcoxon_p),
                number(c.effect_size),
            ]
        )
    header = ["b - a", "metric", "pairs", "over", "mean difference", "95 % CI", "Wilcoxon p", "d_z"]
    return [*lines, *_table(header, body), ""]


def seed_figures(study, rows: Sequence[Mapping], units: Mapping[str, Shown]) -> list[str]:
    """The seed's figures that are no table (a range, an "about") beside ours: each figure's
    metrics over all the study's ok trials that have a value (least, mean, largest)."""
    figures = study.seed_figures
    if figures is None:
        return []
    lines = [f"## Beside the seed's figures (slide {figures.slide})", "", f"Source: {figures.source}.", ""]
    lines += ["Ours: over every trial of the study that has a value.", ""]
    header = ["figure", "seed", "ours: metric", "least", "mean", "largest", "n"]
    body = []
    for what, seed, metrics in figures.figures:
        for metric in metrics:
            values = [
                float(row[metric]) for row in rows if row["status"] == "ok" and row.get(metric) is not None
            ]
            values = [value for value in values if math.isfinite(value)]
            show = units[metric] if metric in units else shown_in_rows(metric, rows)
            cells = (
                [number(v * show.factor) for v in (min(values), sum(values) / len(values), max(values))]
                if values
                else ["-"] * 3
            )
            body.append([what, seed, show.label(metric), *cells, str(len(values))])
            what = seed = ""  # once per figure
    return [*lines, *_table(header, body), ""]


def seed_table(study, summaries: Summaries) -> list[str]:
    """The seed's table row for row beside ours: its label, its mean ± sd and ours in its unit."""
    table = study.seed_table
    if table is None:
        return []
    lines = [
        f"## Beside the seed's table (slide {table.slide})",
        "",
        f"Source: {table.source}. Ours: mean ± SD over",
    ]
    lines += ["our trials, scaled to the seed's unit; n is our number of trials.", ""]
    for label, _, spread in table.columns.values():
        if spread is not None:  # the seed's ± is not a spread across its trials
            lines += [
                f"Ours for {label}: the mean ± the mean of `{spread}` over our trials (as the seed's ±).",
                "",
            ]
    header = ["condition", "seed's label"]
    for label, _, _ in table.columns.values():
        header += [f"seed: {label}", f"ours: {label}"]
    header.append("n (ours)")
    body = []
    for condition, (label, seed_values) in table.rows.items():
        ours = summaries.get(condition, {})
        line, counts = [condition, label], []  # our n per column: numbers, sorted as numbers
        for metric, (_, scale, spread) in table.columns.items():
            summary = ours.get(metric)
            if metric in seed_values:  # the seed's numbers as the study file gives them
                line.append("{:g} ± {:g}".format(*seed_values[metric]))
            else:
                line.append("-")
            width = None if summary is None else summary.sd
            if spread is not None and summary is not None:
                width = ours[spread].mean if spread in ours else math.nan
            line.append("-" if summary is None else mean_sd(summary.mean, width, scale))
            if summary is not None:
                counts.append(summary.n)
        body.append([*line, "/".join(str(n) for n in sorted(set(counts))) or "-"])
    return [*lines, *_table(header, body), ""]


def failures(rows: Sequence[Mapping]) -> list[str]:
    failed = [row for row in rows if row["status"] != "ok"]
    if not failed:
        return []
    body = [
        [r["condition"], r.get("subject"), r["seed"], str(r.get("message") or "").replace("|", "/")]
        for r in failed
    ]
    return [
        f"## Failed trials ({len(failed)})",
        "",
        *_table(["condition", "subject", "seed", "error"], body),
        "",
    ]


def write_report(
    out: Path, study, rows: Sequence[Mapping], summaries: Summaries, comparisons: Sequence[Comparison]
) -> list[Path]:
    """out/report.md and the PNGs (teleop/study/plots.py); the files written, report.md first."""
    # matplotlib (about 0.6 s of imports) only here: a script that imports run_study has its
    # pool's workers import it too (spawn imports the script), and they never plot
    from teleop.study.plots import write_plots

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    images = write_plots(out, study, rows)
    ok = sum(row["status"] == "ok" for row in rows)
    lines = [f"# Study `{study.name}`", "", f"Study file: `{study.file}`. Trials: {len(rows)} ({ok} ok,"]
    lines[-1] += f" {len(rows) - ok} failed); {len(study.conditions)} conditions."
    # a metric's unit over all its values, the same in the tables and the plots (units.py)
    units = {metric: shown_in_rows(metric, rows) for metric in study.metrics}
    units |= {c.metric: shown_in_rows(c.metric, rows) for c in comparisons if c.metric not in units}
    lines += ["", *seed_table(study, summaries), *seed_figures(study, rows, units)]
    lines += condition_tables(study, summaries, units)
    lines += [*comparison_table(comparisons, units), *failures(rows), "## Plots", ""]
    lines += [f"![{image.stem}]({image.name})" for image in images]
    report = out / "report.md"
    atomic_write_text(report, "\n".join(lines) + "\n")
    return [report, *images]


def main_table(study, summaries: Summaries, rows: Sequence[Mapping] | None = None) -> str:
    """A row per condition, a column per metric: mean ± SD (n) in the shown units (chosen over
    the rows as the report does, or over the summaries without them); aligned text."""
    units = {
        metric: shown_in_summaries(metric, summaries) if rows is None else shown_in_rows(metric, rows)
        for metric in study.metrics
    }
    header = ["condition"] + [units[metric].label(metric) for metric in study.metrics]
    lines = [header]
    for condition in study.conditions:
        cells = [condition.name]
        for metric in study.metrics:
            summary, factor = summaries[condition.name][metric], units[metric].factor
            cells.append(f"{mean_sd(summary.mean, summary.sd, factor)} (n={summary.n})")
        lines.append(cells)
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    text = [
        "  ".join(cell.ljust(width) for cell, width in zip(line, widths, strict=True)).rstrip()
        for line in lines
    ]
    return "\n".join([f"{study.name}: mean ± SD (n)", text[0], "  ".join("-" * w for w in widths), *text[1:]])
