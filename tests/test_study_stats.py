"""Study statistics (teleop/study/stats.py) against values computed by hand: the summaries' t
intervals, the paired comparisons (the Wilcoxon p against an exact enumeration of the signs) and
the files they are written to."""

from __future__ import annotations

import csv
import itertools
import json
import math
from pathlib import Path

import pytest

from teleop.study.stats import compare, mean_interval, summarize, write_summary

T_975_3 = 3.182446305284263  # t(0.975) with 3 degrees of freedom (any t table: 3.182)


def row(condition: str, seed: int, value: float, subject: int | None = 1, status: str = "ok") -> dict:
    return {"condition": condition, "subject": subject, "seed": seed, "status": status, "error_m": value}


def test_the_summary_of_1_2_3_4() -> None:
    rows = [row("a", seed, float(seed)) for seed in (1, 2, 3, 4)]
    rows += [row("a", 5, 100.0, status="error"), row("a", 6, math.nan), row("b", 1, 7.0)]
    found = summarize(rows, ["a", "b"], ["error_m"])
    a = found["a"]["error_m"]
    sd = math.sqrt(5.0 / 3.0)  # squares of -1.5, -0.5, 0.5, 1.5: 5, over n - 1 = 3
    assert (a.n, a.mean, a.sd) == (4, 2.5, pytest.approx(sd)) and sd == pytest.approx(1.2910, abs=1e-4)
    half = T_975_3 * sd / 2.0  # SD / sqrt(4) = 0.6455
    assert (a.ci_low, a.ci_high) == (pytest.approx(2.5 - half), pytest.approx(2.5 + half))
    one = found["b"]["error_m"]  # one value: a mean, no SD, no interval
    assert one.n == 1 and one.mean == 7.0 and math.isnan(one.sd) and math.isnan(one.ci_low)
    assert mean_interval([]).n == 0 and math.isnan(mean_interval([]).mean)


def exact_wilcoxon(differences: list[float]) -> float:
    """The two-sided signed-rank p-value by enumerating the 2^n sign assignments of the ranks of
    |d| (no ties, no zeros): 2 min(P(T+ <= t), P(T+ >= t)), at most 1."""
    ranks = {value: rank for rank, value in enumerate(sorted(abs(d) for d in differences), start=1)}
    observed = sum(ranks[abs(d)] for d in differences if d > 0)
    totals = [
        sum(rank for rank, sign in zip(ranks.values(), signs, strict=True) if sign)
        for signs in itertools.product((False, True), repeat=len(differences))
    ]
    low = sum(total <= observed for total in totals) / len(totals)
    high = sum(total >= observed for total in totals) / len(totals)
    return min(1.0, 2.0 * min(low, high))


def test_without_subjects_the_trial_is_the_unit() -> None:
    """A study without subjects (subject None): each pair of trials is one unit."""
    a_values = {1: 1.0, 2: 2.0, 3: 3.0, 4: 4.0, 5: 5.0, 6: 6.0}
    diffs = {1: 1.5, 2: -0.5, 3: 2.0, 4: 3.0, 5: 0.25, 6: 1.0}
    rows = [row("a", seed, value, None) for seed, value in a_values.items()]
    # b's rows in another order, with an unpaired trial and a failed one that must not count
    rows += [row("b", seed, a_values[seed] + diffs[seed], None) for seed in reversed(list(diffs))]
    rows += [row("b", 9, 50.0, None), row("a", 7, 1.0, None), row("b", 7, 90.0, None, status="error")]
    (found,) = compare(rows, [("a", "b")], ["error_m"])
    d = list(diffs.values())
    mean = sum(d) / 6  # 7.25 / 6
    sd = math.sqrt(sum((x - mean) ** 2 for x in d) / 5)
    assert (found.a, found.b, found.metric, found.n_pairs) == ("a", "b", "error_m", 6)
    assert (found.n_units, found.unit) == (6, "trial")
    assert found.mean_diff == pytest.approx(mean) and found.effect_size == pytest.approx(mean / sd)
    half = 2.570581835636314 * sd / math.sqrt(6)  # t(0.975) with 5 degrees of freedom: 2.571
    assert (found.ci_low, found.ci_high) == (pytest.approx(mean - half), pytest.approx(mean + half))
    # ranks of |d|: 0.25 1, 0.5 2, 1.0 3, 1.5 4, 2.0 5, 3.0 6; T+ = 21 - 2 = 19; T+ >= 19 when
    # the negative ranks sum to <= 2: none, {1} or {2}, 3 of the 64 sign sets; two-sided: 6 / 64
    assert exact_wilcoxon(d) == pytest.approx(6 / 64)
    assert found.wilcoxon_p == pytest.approx(exact_wilcoxon(d))
    summary = summarize(rows, ["a"], ["error_m"])["a"]["error_m"]  # seeds 1-7: 1..6 and 1
    assert (summary.n, summary.n_units, summary.ci_unit) == (7, 7, "trial")


T_975_1 = 12.706204736174698  # t(0.975) with 1 degree of freedom (any t table: 12.71)


def subject_rows() -> list[dict]:
    """2 subjects x 3 seeds. a: subject 1 has 1, 2, 3, subject 2 has 4, 5, 6. b - a: subject 1
    1, 2, 3 (its mean 2), subject 2 0.5, -0.5, 3 (its mean 1)."""
    a_values = {(1, 1): 1.0, (1, 2): 2.0, (1, 3): 3.0, (2, 1): 4.0, (2, 2): 5.0, (2, 3): 6.0}
    diffs = {(1, 1): 1.0, (1, 2): 2.0, (1, 3): 3.0, (2, 1): 0.5, (2, 2): -0.5, (2, 3): 3.0}
    rows = [row("a", seed, value, subject) for (subject, seed), value in a_values.items()]
    rows += [row("b", seed, a_values[(s, seed)] + d, s) for (s, seed), d in reversed(diffs.items())]
    # neither counts: an unpaired trial of subject 2, a failed one of subject 1
    return [*rows, row("b", 9, 50.0, 2), row("a", 4, 1.0, 1), row("b", 4, 90.0, 1, status="error")]


def test_with_subjects_the_subject_is_the_unit_of_a_comparison() -> None:
    (found,) = compare(subject_rows(), [("a", "b")], ["error_m"])
    # the units: the subjects' mean differences 2 and 1; mean 1.5, SD sqrt(0.5^2 + 0.5^2) = 0.7071
    assert (found.n_pairs, found.n_units, found.unit) == (6, 2, "subject")
    sd = math.sqrt(0.5)
    assert found.mean_diff == pytest.approx(1.5) and found.effect_size == pytest.approx(1.5 / sd)
    half = T_975_1 * sd / math.sqrt(2)  # 12.71 x 0.5 = 6.353
    assert (found.ci_low, found.ci_high) == (pytest.approx(1.5 - half), pytest.approx(1.5 + half))
    # two positive units: T+ = 3, reached by 1 of the 4 sign sets; two-sided 2 / 4, the smallest
    # p two units can give
    assert found.wilcoxon_p == pytest.approx(0.5) and exact_wilcoxon([2.0, 1.0]) == 0.5


def test_with_subjects_a_summarys_ci_is_over_the_subjects_means() -> None:
    summary = summarize(subject_rows(), ["a"], ["error_m"])["a"]["error_m"]
    # n, mean and SD over the 7 ok trials 1..6 and 1: mean 22 / 7, SD by hand
    values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 1.0]
    mean = 22.0 / 7.0
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / 6)
    assert (summary.n, summary.mean, summary.sd) == (7, pytest.approx(mean), pytest.approx(sd))
    # the CI over the subjects' means: subject 1 (1 + 2 + 3 + 1) / 4 = 1.75, subject 2 5;
    # their mean 3.375, SD 3.25 / sqrt(2) = 2.298, half 12.71 x 2.298 / sqrt(2) = 12.71 x 1.625
    assert (summary.n_units, summary.ci_unit) == (2, "subject")
    half = T_975_1 * 1.625
    assert summary.ci_low == pytest.approx(3.375 - half) and summary.ci_high == pytest.approx(3.375 + half)


def test_fewer_than_two_nonzero_differences_have_no_p() -> None:
    rows = [row("a", seed, 1.0) for seed in (1, 2, 3)] + [
        row("b", 1, 2.0),
        row("b", 2, 1.0),
        row("b", 3, 1.0),
    ]
    (found,) = compare(rows, [("a", "b")], ["error_m"])
    assert found.n_pairs == 3 and found.mean_diff == pytest.approx(1 / 3)
    assert math.isnan(found.wilcoxon_p)
    same = [row("a", 1, 1.0), row("b", 1, 1.0), row("a", 2, 2.0), row("b", 2, 2.0)]
    (equal,) = compare(same, [("a", "b")], ["error_m"])
    assert equal.mean_diff == 0.0 and math.isnan(equal.effect_size) and math.isnan(equal.wilcoxon_p)


def test_two_trials_of_one_pair_key_are_refused() -> None:
    rows = [row("a", 1, 1.0), row("a", 1, 2.0), row("b", 1, 1.0)]
    with pytest.raises(ValueError, match=r"condition 'a'.*\(1, 1\)"):
        compare(rows, [("a", "b")], ["error_m"])


def test_the_summary_files(tmp_path: Path) -> None:
    rows = [row("a", seed, float(seed)) for seed in (1, 2, 3, 4)] + [row("b", 1, 7.0)]
    summaries = summarize(rows, ["a", "b"], ["error_m"])
    comparisons = compare(rows, [("a", "b")], ["error_m"])
    csv_path, json_path = write_summary(tmp_path / "out", summaries, comparisons)
    with open(csv_path, newline="") as handle:
        lines = list(csv.DictReader(handle))
    assert [(line["condition"], line["metric"], line["n"]) for line in lines] == [
        ("a", "error_m", "4"),
        ("b", "error_m", "1"),
    ]
    assert float(lines[0]["mean"]) == 2.5 and float(lines[0]["ci_high"]) == pytest.approx(
        2.5 + T_975_3 * 0.6455, abs=1e-3
    )
    assert lines[1]["sd"] == "" and lines[1]["mean"] == "7.0"  # NaN is empty
    assert (lines[0]["n_units"], lines[0]["ci_unit"]) == ("4", "trial")
    document = json.loads(json_path.read_text())
    assert (
        document["summaries"]["a"]["error_m"]["n"] == 4
        and document["summaries"]["b"]["error_m"]["sd"] is None
    )
    (only,) = document["comparisons"]
    assert only["n_pairs"] == 1 and only["mean_diff"] == 6.0 and only["wilcoxon_p"] is None
    assert (only["n_units"], only["unit"]) == (1, "trial")
