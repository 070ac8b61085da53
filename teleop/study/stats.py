"""A study's statistics: per-condition summaries of each metric (n, mean, SD, 95 % t interval)
and paired comparisons of two conditions (the mean difference with its 95 % t interval, the
Wilcoxon signed-rank p-value and the effect size d_z), written to summary.csv and summary.json
(docs/study_metrics.md has the formulas).

Only rows with `status` "ok" and a finite value of the metric count: a failed trial, or one with
nothing to measure (NaN), is left out of that metric's n.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

CONFIDENCE = 0.95  # the intervals' level


@dataclass(frozen=True)
class MetricSummary:
    """One metric in one condition: `n` finite values, their mean, sample SD (ddof 1) and the 95 %
    t interval of the mean (NaN where n is too small: no mean at n = 0, no SD or CI at n = 1)."""

    n: int
    mean: float
    sd: float
    ci_low: float
    ci_high: float


@dataclass(frozen=True)
class Comparison:
    """Condition `b` against `a` on `metric`, over `n_pairs` trials paired on (subject, seed):
    `mean_diff` the mean of b - a, its 95 % t interval, `wilcoxon_p` the two-sided signed-rank
    p-value (NaN with fewer than 2 nonzero differences), `effect_size` d_z = mean / SD of the
    differences (NaN with fewer than 2 pairs or an SD of 0)."""

    a: str
    b: str
    metric: str
    n_pairs: int
    mean_diff: float
    ci_low: float
    ci_high: float
    wilcoxon_p: float
    effect_size: float


def mean_interval(values: Sequence[float]) -> MetricSummary:
    """n, mean, SD (ddof 1) and the 95 % t interval mean +- t(0.975, n - 1) SD / sqrt(n)."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    if n == 0:
        return MetricSummary(0, math.nan, math.nan, math.nan, math.nan)
    mean = float(values.mean())
    if n == 1:
        return MetricSummary(1, mean, math.nan, math.nan, math.nan)
    sd = float(values.std(ddof=1))
    half = float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1)) * sd / math.sqrt(n)
    return MetricSummary(n, mean, sd, mean - half, mean + half)


def _number(value: Any) -> float:
    """A row's metric value as a float (None: NaN)."""
    return math.nan if value is None else float(value)


def _ok(rows: Sequence[Mapping], condition: str) -> list[Mapping]:
    return [row for row in rows if row["condition"] == condition and row["status"] == "ok"]


def summarize(
    rows: Sequence[Mapping], conditions: Sequence[str], metrics: Sequence[str]
) -> dict[str, dict[str, MetricSummary]]:
    """condition -> metric -> its summary over the condition's ok rows with a finite value."""
    result: dict[str, dict[str, MetricSummary]] = {}
    for condition in conditions:
        ok = _ok(rows, condition)
        result[condition] = {}
        for metric in metrics:
            values = [v for v in (_number(row.get(metric)) for row in ok) if math.isfinite(v)]
            result[condition][metric] = mean_interval(values)
    return result


def _pair_key(row: Mapping) -> tuple[int | None, int]:
    """(subject, seed): a subject of None or NaN (a study without subjects) is None."""
    subject = row.get("subject")
    if subject is not None and isinstance(subject, float) and math.isnan(subject):
        subject = None
    return (None if subject is None else int(subject), int(row["seed"]))


def _keyed(rows: Sequence[Mapping], condition: str) -> dict[tuple[int | None, int], Mapping]:
    keyed: dict[tuple[int | None, int], Mapping] = {}
    for row in _ok(rows, condition):
        key = _pair_key(row)
        if key in keyed:
            raise ValueError(f"condition {condition!r}: two ok trials of (subject, seed) {key}: expected one")
        keyed[key] = row
    return keyed


def paired(a: str, b: str, metric: str, differences: Sequence[float]) -> Comparison:
    """The comparison of the paired differences b - a."""
    diff = np.asarray(differences, dtype=float)
    interval = mean_interval(diff)
    nonzero = np.count_nonzero(diff)
    # scipy's default: zero differences dropped ("wilcox"), the exact null distribution when
    # n <= 50 with no ties, else the normal approximation
    p = float(stats.wilcoxon(diff, alternative="two-sided").pvalue) if nonzero >= 2 else math.nan
    sd = interval.sd
    effect = interval.mean / sd if math.isfinite(sd) and sd > 0.0 else math.nan
    return Comparison(a, b, metric, len(diff), interval.mean, interval.ci_low, interval.ci_high, p, effect)


def compare(
    rows: Sequence[Mapping], pairs: Sequence[tuple[str, str]], metrics: Sequence[str]
) -> list[Comparison]:
    """Each pair (a, b) on each metric: the trials of a and b with the same (subject, seed), both
    ok and both finite, their differences b - a."""
    result = []
    for a, b in pairs:
        first, second = _keyed(rows, a), _keyed(rows, b)
        keys = sorted(first.keys() & second.keys(), key=lambda k: (k[0] is not None, k[0] or 0, k[1]))
        for metric in metrics:
            diffs = [
                _number(second[key].get(metric)) - _number(first[key].get(metric))
                for key in keys
                if math.isfinite(_number(first[key].get(metric)) + _number(second[key].get(metric)))
            ]
            result.append(paired(a, b, metric, diffs))
    return result


def _plain(value: Any) -> Any:
    """A value for JSON: a non-finite float is null."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _replace(path: Path, text: str) -> None:
    """Write `text` to `path` through a temporary file (a reader never sees half a file)."""
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


def write_summary(
    out: Path, summaries: Mapping[str, Mapping[str, MetricSummary]], comparisons: Sequence[Comparison]
) -> tuple[Path, Path]:
    """out/summary.csv (condition, metric, n, mean, sd, ci_low, ci_high; empty: NaN) and
    out/summary.json ({"summaries": condition -> metric -> figures, "comparisons": [...]}; null:
    NaN)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    columns = ["condition", "metric", *(f.name for f in fields(MetricSummary))]
    lines = [columns]
    for condition, by_metric in summaries.items():
        for metric, summary in by_metric.items():
            figures = [_plain(v) for v in asdict(summary).values()]
            lines.append([condition, metric, *("" if v is None else repr(v) for v in figures)])
    csv_path, json_path = out / "summary.csv", out / "summary.json"
    with open(out / ".summary.csv.tmp", "w", newline="") as handle:
        csv.writer(handle).writerows(lines)
    os.replace(out / ".summary.csv.tmp", csv_path)
    document = {
        "summaries": {
            condition: {m: {k: _plain(v) for k, v in asdict(s).items()} for m, s in by_metric.items()}
            for condition, by_metric in summaries.items()
        },
        "comparisons": [{k: _plain(v) for k, v in asdict(c).items()} for c in comparisons],
    }
    _replace(json_path, json.dumps(document, indent=1) + "\n")
    return csv_path, json_path
