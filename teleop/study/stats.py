"""A study's statistics: per-condition summaries of each metric (n, mean, SD, 95 % t interval)
and paired comparisons of two conditions (the mean difference with its 95 % t interval, the
Wilcoxon signed-rank p-value and the effect size d_z), written to summary.csv and summary.json
(docs/study_metrics.md has the formulas).

The unit of a CI and a test is the trial, or the subject when the rows carry several subjects:
a subject's trials share its tremor, drift, delay and speed, so they are not independent, and
25 trials of 5 subjects are 5 units, not 25.

Only rows with `status` "ok" and a finite value of the metric count: a failed trial, or one with
nothing to measure (NaN), is left out of that metric's n.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from teleop.study.results import atomic_write_text

CONFIDENCE = 0.95  # the intervals' level


TRIAL, SUBJECT = "trial", "subject"  # the units a CI or a test is computed over


@dataclass(frozen=True)
class MetricSummary:
    """One metric in one condition: `n` finite trial values, their mean and sample SD (ddof 1),
    and the 95 % t interval of the mean over `n_units` units of `ci_unit`: the trials ("trial",
    n_units = n), or, in a study with several subjects, the subjects' means ("subject": the
    trials of one subject are not independent). NaN where there are too few: no mean at n = 0,
    no SD at n = 1, no CI with fewer than 2 units."""

    n: int
    mean: float
    sd: float
    ci_low: float
    ci_high: float
    n_units: int
    ci_unit: str


@dataclass(frozen=True)
class Comparison:
    """Condition `b` against `a` on `metric`, over `n_pairs` trials paired on (subject, seed).
    The figures are over `n_units` units of `unit`: the pairs' differences ("trial"), or, in a
    study with several subjects, each subject's mean of its pairs' differences ("subject").
    `mean_diff` the mean of b - a over the units, its 95 % t interval, `wilcoxon_p` the two-sided
    signed-rank p-value over the units (NaN with fewer than 2 nonzero), `effect_size` d_z =
    mean / SD of the units' differences (NaN with fewer than 2 units or an SD of 0)."""

    a: str
    b: str
    metric: str
    n_pairs: int
    mean_diff: float
    ci_low: float
    ci_high: float
    wilcoxon_p: float
    effect_size: float
    n_units: int
    unit: str


def mean_interval(values: Sequence[float]) -> MetricSummary:
    """n, mean, SD (ddof 1) and the 95 % t interval mean +- t(0.975, n - 1) SD / sqrt(n), over
    the values as independent units (ci_unit "trial")."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    if n == 0:
        return MetricSummary(0, math.nan, math.nan, math.nan, math.nan, 0, TRIAL)
    mean = float(values.mean())
    if n == 1:
        return MetricSummary(1, mean, math.nan, math.nan, math.nan, 1, TRIAL)
    sd = float(values.std(ddof=1))
    half = float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1)) * sd / math.sqrt(n)
    return MetricSummary(n, mean, sd, mean - half, mean + half, n, TRIAL)


def _number(value: Any) -> float:
    """A row's metric value as a float (None: NaN)."""
    return math.nan if value is None else float(value)


def _subject(row: Mapping) -> int | None:
    """A row's subject: None or NaN (a study without subjects) is None."""
    subject = row.get("subject")
    if subject is None or (isinstance(subject, float) and math.isnan(subject)):
        return None
    return int(subject)


def unit_of(rows: Sequence[Mapping]) -> str:
    """SUBJECT when the rows carry more than one distinct subject, else TRIAL."""
    return SUBJECT if len({_subject(row) for row in rows} - {None}) > 1 else TRIAL


def by_unit(rows: Sequence[Mapping], values: Sequence[float], unit: str) -> np.ndarray:
    """The values (one per row, finite) as units: themselves (TRIAL), or each subject's mean
    (SUBJECT, in the order of the subjects' ids)."""
    if unit == TRIAL:
        return np.asarray(values, dtype=float)
    groups: dict[int | None, list[float]] = {}
    for row, value in zip(rows, values, strict=True):
        groups.setdefault(_subject(row), []).append(value)
    return np.asarray([np.mean(groups[key]) for key in sorted(groups, key=lambda k: (k is not None, k or 0))])


def summary_over(rows: Sequence[Mapping], metric: str, unit: str) -> MetricSummary:
    """The summary of `metric` over the rows with a finite value: n, mean and SD over the trials,
    the CI over `unit` (TRIAL: the trials; SUBJECT: the subjects' means)."""
    kept = [(row, v) for row in rows if math.isfinite(v := _number(row.get(metric)))]
    trials = mean_interval([v for _, v in kept])
    if unit == TRIAL:
        return trials
    units = mean_interval(by_unit([r for r, _ in kept], [v for _, v in kept], unit))
    return MetricSummary(trials.n, trials.mean, trials.sd, units.ci_low, units.ci_high, units.n, SUBJECT)


def _ok(rows: Sequence[Mapping], condition: str) -> list[Mapping]:
    return [row for row in rows if row["condition"] == condition and row["status"] == "ok"]


def summarize(
    rows: Sequence[Mapping], conditions: Sequence[str], metrics: Sequence[str]
) -> dict[str, dict[str, MetricSummary]]:
    """condition -> metric -> its summary over the condition's ok rows with a finite value; the
    CI over the subjects' means when the rows carry several subjects (`unit_of`)."""
    unit = unit_of(rows)
    return {
        condition: {metric: summary_over(_ok(rows, condition), metric, unit) for metric in metrics}
        for condition in conditions
    }


def _pair_key(row: Mapping) -> tuple[int | None, int]:
    """(subject, seed)."""
    return (_subject(row), int(row["seed"]))


def _keyed(rows: Sequence[Mapping], condition: str) -> dict[tuple[int | None, int], Mapping]:
    keyed: dict[tuple[int | None, int], Mapping] = {}
    for row in _ok(rows, condition):
        key = _pair_key(row)
        if key in keyed:
            raise ValueError(f"condition {condition!r}: two ok trials of (subject, seed) {key}: expected one")
        keyed[key] = row
    return keyed


def paired(
    a: str, b: str, metric: str, differences: Sequence[float], n_pairs: int | None = None, unit: str = TRIAL
) -> Comparison:
    """The comparison over the units' differences b - a (`n_pairs`: the trials behind them, by
    default one per difference)."""
    diff = np.asarray(differences, dtype=float)
    interval = mean_interval(diff)
    nonzero = np.count_nonzero(diff)
    # scipy's default: zero differences dropped ("wilcox"), the exact null distribution when
    # n <= 50 with no ties, else the normal approximation
    p = float(stats.wilcoxon(diff, alternative="two-sided").pvalue) if nonzero >= 2 else math.nan
    sd = interval.sd
    effect = interval.mean / sd if math.isfinite(sd) and sd > 0.0 else math.nan
    pairs = len(diff) if n_pairs is None else n_pairs
    return Comparison(
        a, b, metric, pairs, interval.mean, interval.ci_low, interval.ci_high, p, effect, len(diff), unit
    )


def compare(
    rows: Sequence[Mapping], pairs: Sequence[tuple[str, str]], metrics: Sequence[str]
) -> list[Comparison]:
    """Each pair (a, b) on each metric: the trials of a and b with the same (subject, seed), both
    ok and both finite, their differences b - a; with several subjects (`unit_of`) each
    subject's mean difference is one unit."""
    unit, result = unit_of(rows), []
    for a, b in pairs:
        first, second = _keyed(rows, a), _keyed(rows, b)
        keys = sorted(first.keys() & second.keys(), key=lambda k: (k[0] is not None, k[0] or 0, k[1]))
        for metric in metrics:
            kept = [
                (first[key], d)
                for key in keys
                if math.isfinite(d := _number(second[key].get(metric)) - _number(first[key].get(metric)))
            ]
            units = by_unit([r for r, _ in kept], [d for _, d in kept], unit)
            result.append(paired(a, b, metric, units, len(kept), unit))
    return result


def _plain(value: Any) -> Any:
    """A value for JSON: a non-finite float is null."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _cell(value: Any) -> str:
    """A CSV cell: NaN empty, a float as repr (exact), anything else as text."""
    value = _plain(value)
    return "" if value is None else repr(value) if isinstance(value, float) else str(value)


def write_summary(
    out: Path, summaries: Mapping[str, Mapping[str, MetricSummary]], comparisons: Sequence[Comparison]
) -> tuple[Path, Path]:
    """out/summary.csv (condition, metric, n, mean, sd, ci_low, ci_high, n_units, ci_unit; empty:
    NaN) and out/summary.json ({"summaries": condition -> metric -> figures, "comparisons":
    [...]}; null: NaN)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lines = [["condition", "metric", *(f.name for f in fields(MetricSummary))]]
    for condition, by_metric in summaries.items():
        for metric, summary in by_metric.items():
            lines.append([condition, metric, *(_cell(v) for v in asdict(summary).values())])
    csv_path, json_path = out / "summary.csv", out / "summary.json"
    buffer = io.StringIO(newline="")
    csv.writer(buffer).writerows(lines)
    atomic_write_text(csv_path, buffer.getvalue())
    document = {
        "summaries": {
            condition: {m: {k: _plain(v) for k, v in asdict(s).items()} for m, s in by_metric.items()}
            for condition, by_metric in summaries.items()
        },
        "comparisons": [{k: _plain(v) for k, v in asdict(c).items()} for c in comparisons],
    }
    atomic_write_text(json_path, json.dumps(document, indent=1) + "\n")
    return csv_path, json_path
