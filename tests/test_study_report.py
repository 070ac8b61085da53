"""The study report (teleop/study/report.py, plots.py) for synthetic rows: the files, the seed's
numbers beside ours in the seed's units, the tables in readable units, the terminal's table. The
study is a stand-in with the attributes of teleop/study/config.py's StudyConfig."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.image
import pytest

from teleop.study import plots
from teleop.study.config import SeedFigures
from teleop.study.report import main_table, write_report
from teleop.study.stats import compare, summarize
from teleop.study.units import Shown, shown, shown_in_rows


@dataclass(frozen=True)
class Condition:
    name: str
    levels: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class PlotSpec:
    kind: str
    metric: str
    x: str
    hue: str | None = None
    facet: str | None = None


@dataclass(frozen=True)
class SeedTable:
    slide: int
    source: str
    columns: dict
    rows: dict


@dataclass(frozen=True)
class Study:
    name: str
    file: str
    conditions: tuple[Condition, ...]
    metrics: tuple[str, ...]
    comparisons: tuple[tuple[str, str], ...] = ()
    factors: tuple[str, ...] = ()
    plots: tuple[PlotSpec, ...] = ()
    seed_table: SeedTable | None = None
    seed_figures: SeedFigures | None = None


PATH_STUDY = Study(
    "path_tracing",
    "configs/studies/path_tracing.yaml",
    (Condition("freehand"), Condition("guided")),
    ("path_error_mean_m", "completion_s"),
    comparisons=(("freehand", "guided"),),
    seed_table=SeedTable(
        60,
        "M. Li et al. (seed slide 60): 5 trials",
        {"path_error_mean_m": ("error (mm)", 1000.0, None), "completion_s": ("time (s)", 1.0, None)},
        {
            "freehand": ("free hand", {"path_error_mean_m": (1.819, 1.126), "completion_s": (26.611, 1.863)}),
            "guided": (
                "robot guidance",
                {"path_error_mean_m": (0.763, 0.395), "completion_s": (17.237, 1.848)},
            ),
        },
    ),
)


def trial(condition: str, seed: int, status: str = "ok", **metrics: float) -> dict:
    return {"study": "s", "condition": condition, "subject": 1, "seed": seed, "status": status, **metrics}


def path_rows() -> list[dict]:
    rows = [
        trial("freehand", seed, path_error_mean_m=error, completion_s=time)
        for seed, error, time in ((1, 0.001, 20.0), (2, 0.0015, 22.0), (3, 0.002, 24.0))
    ]
    rows += [
        trial("guided", seed, path_error_mean_m=error, completion_s=time)
        for seed, error, time in ((1, 0.0004, 15.0), (2, 0.0006, 16.0), (3, 0.0005, 18.0))
    ]
    nan = float("nan")
    rows.append(
        trial("guided", 4, "error", path_error_mean_m=nan, completion_s=nan) | {"message": "SimError: boom"}
    )
    return rows


def test_the_report_puts_ours_beside_the_seeds_in_its_units(tmp_path: Path) -> None:
    rows = path_rows()
    summaries = summarize(rows, ["freehand", "guided"], PATH_STUDY.metrics)
    comparisons = compare(rows, PATH_STUDY.comparisons, PATH_STUDY.metrics)
    files = write_report(tmp_path, PATH_STUDY, rows, summaries, comparisons)
    assert files[0] == tmp_path / "report.md" and all(path.is_file() for path in files)
    assert {path.name for path in files[1:]} == {"path_error_mean_m.png", "completion_s.png"}
    text = files[0].read_text()
    assert "# Study `path_tracing`" in text and "configs/studies/path_tracing.yaml" in text
    assert "slide 60" in text and "M. Li et al. (seed slide 60): 5 trials" in text
    # the seed's row beside ours: 1.5 ± 0.5 mm and 22 ± 2 s over freehand's 3 trials
    assert "| freehand | free hand | 1.819 ± 1.126 | 1.5 ± 0.5 | 26.611 ± 1.863 | 22 ± 2 | 3 |" in text
    assert "| guided | robot guidance | 0.763 ± 0.395 | 0.5 ± 0.1 |" in text
    # the per-condition table in mm: t(0.975, 2) = 4.3027, 0.5 / sqrt(3) mm: 1.5 ± 1.242 mm
    assert "### path_error_mean_m (mm)" in text
    assert "| freehand | 3 | 1.5 ± 0.5 | [0.2579, 2.742] | 3 trials |" in text
    # guided - freehand, paired on seeds 1-3: -0.6, -0.9, -1.5 mm, mean -1 mm; one subject: the
    # trial is the unit
    assert "| guided - freehand | path_error_mean_m | 3 | 3 trials | -1 mm |" in text
    assert "## Failed trials (1)" in text and "SimError: boom" in text
    assert "![completion_s](completion_s.png)" in text


def test_with_subjects_the_tables_say_the_units_are_the_subjects(tmp_path: Path) -> None:
    """2 subjects x 2 seeds: the CI and the test are over the 2 subjects' means."""
    # freehand 2, 3 mm (subject 1) and 4, 5 mm (subject 2); guided 1 mm less for subject 1, 2 mm
    # less for subject 2
    rows = [
        trial(condition, seed, path_error_mean_m=error + shift * subject, completion_s=20.0)
        | {"subject": subject}
        for condition, shift in (("freehand", 0.0), ("guided", -0.001))
        for subject, seed, error in ((1, 1, 0.002), (1, 2, 0.003), (2, 1, 0.004), (2, 2, 0.005))
    ]
    summaries = summarize(rows, ["freehand", "guided"], PATH_STUDY.metrics)
    comparisons = compare(rows, PATH_STUDY.comparisons, PATH_STUDY.metrics)
    text = write_report(tmp_path, PATH_STUDY, rows, summaries, comparisons)[0].read_text()
    # freehand: subjects' means 2.5 and 4.5 mm, mean 3.5, SD 1.414, half 12.71 x 1 = 12.71 mm
    assert "| freehand | 4 | 3.5 ± 1.291 | [-9.206, 16.21] | 2 subjects' means |" in text
    # guided - freehand: subject 1 -1 mm, subject 2 -2 mm: mean -1.5 mm over 2 subjects, p 0.5
    assert "| guided - freehand | path_error_mean_m | 4 | 2 subjects' mean differences | -1.5 mm |" in text
    assert "| -1.5 mm | [-7.853, 4.853] | 0.5 | -2.121 |" in text


def test_the_terminal_table(tmp_path: Path) -> None:
    summaries = summarize(path_rows(), ["freehand", "guided"], PATH_STUDY.metrics)
    lines = main_table(PATH_STUDY, summaries).splitlines()
    assert lines[0] == "path_tracing: mean ± SD (n)"
    assert lines[1].split() == ["condition", "path_error_mean_m", "[mm]", "completion_s", "[s]"]
    assert lines[3].split() == ["freehand", "1.5", "±", "0.5", "(n=3)", "22", "±", "2", "(n=3)"]


FACTORS = ("limit", "speed", "angle")
PEEL_STUDY = Study(
    "peel_limiting",
    "configs/studies/peel_limiting.yaml",
    tuple(
        Condition(
            f"limit={limit},speed={speed},angle={angle}", {"limit": limit, "speed": speed, "angle": angle}
        )
        for limit in ("on", "off")
        for speed in ("0.2", "0.5", "1.0")
        for angle in ("45", "90")
    ),
    ("tears", "peak_tissue_force_n"),
    factors=FACTORS,
    plots=(
        PlotSpec("rate", "tears", "speed", hue="limit", facet="angle"),
        PlotSpec("line", "peak_tissue_force_n", "speed", hue="limit"),
    ),
)


def peel_rows() -> list[dict]:
    """Without the limit the flap tears in more of the trials the faster the pull."""
    rows = []
    for condition in PEEL_STUDY.conditions:
        limit, speed = condition.levels["limit"], float(condition.levels["speed"])
        for seed in range(1, 5):
            tears = float(limit == "off" and seed <= 4 * speed)
            force = 0.005 + (0.004 * speed if limit == "off" else 0.0) + 0.0002 * seed
            rows.append(
                trial(condition.name, seed, tears=tears, peak_tissue_force_n=force) | condition.levels
            )
    return rows


def test_the_factor_plots_and_their_levels(tmp_path: Path) -> None:
    rows = peel_rows()
    names = [condition.name for condition in PEEL_STUDY.conditions]
    summaries = summarize(rows, names, PEEL_STUDY.metrics)
    files = write_report(tmp_path, PEEL_STUDY, rows, summaries, [])
    assert [path.name for path in files[3:]] == ["plot1_rate_tears.png", "plot2_line_peak_tissue_force_n.png"]
    for path in files[1:]:
        height, width, _ = matplotlib.image.imread(path).shape
        assert width >= 600 and height >= 400, path
    text = files[0].read_text()
    # the factor columns, and the forces in mN: limit off at 1 mm/s: 9.5 + 0.2 seed mN
    assert "| condition | limit | speed | angle | n | mean ± SD (mN) | 95 % CI (mN) |" in text
    assert "| limit=off,speed=1.0,angle=45 | off | 1.0 | 45 | 4 | 9.5 ± 0.2582 |" in text
    assert "## Comparisons" not in text


def test_a_line_plot_needs_numeric_levels(tmp_path: Path) -> None:
    study = Study(
        "s",
        "s.yaml",
        (Condition("a", {"k": "low"}), Condition("b", {"k": "high"})),
        ("tears",),
        factors=("k",),
        plots=(PlotSpec("line", "tears", "k"),),
    )
    rows = [trial("a", 1, tears=0.0, k="low"), trial("b", 1, tears=1.0, k="high")]
    with pytest.raises(ValueError, match=r"s\.yaml: plot x 'k': level 'low' is not a number"):
        write_report(tmp_path, study, rows, summarize(rows, ["a", "b"], ["tears"]), [])


def test_a_seed_column_whose_spread_is_within_trials_shows_our_within_trial_spread(tmp_path: Path) -> None:
    """`spread: path_error_sd_m`: the seed's error ± is the SD within its trials, so ours beside
    it is the mean of our trials' path_error_sd_m, not the SD of their means."""
    columns = {"path_error_mean_m": ("error (mm)", 1000.0, "path_error_sd_m")}
    table = SeedTable(60, "seed", columns, {"freehand": ("free hand", {"path_error_mean_m": (1.819, 1.126)})})
    study = Study(
        "path_tracing", "x.yaml", (Condition("freehand"),), ("path_error_mean_m", "path_error_sd_m"),
        seed_table=table,
    )  # fmt: skip
    rows = [
        trial("freehand", seed, path_error_mean_m=error, path_error_sd_m=spread)
        for seed, error, spread in ((1, 0.001, 0.0004), (2, 0.002, 0.0006))
    ]
    text = write_report(tmp_path, study, rows, summarize(rows, ["freehand"], study.metrics), [])[
        0
    ].read_text()
    # means 1.5 mm (SD of the means 0.7071 mm), within-trial SDs 0.4 and 0.6 mm: their mean 0.5 mm
    assert "| freehand | free hand | 1.819 ± 1.126 | 1.5 ± 0.5 | 2 |" in text
    assert "the mean ± the mean of `path_error_sd_m`" in text


def test_a_length_whose_values_are_all_below_0_1_mm_is_shown_in_um() -> None:
    assert shown("overshoot_m", [0.0, 2e-7, math.nan]) == Shown("um", 1e6)  # 0.0002 mm: 0.2 um
    assert shown("overshoot_m", [2e-7, 1e-4]) == Shown("mm", 1e3)  # 0.1 mm is not below 0.1 mm
    assert shown("overshoot_m", [math.nan]) == Shown("mm", 1e3) == shown("overshoot_m")
    assert shown("tremor_rms_m", [1e-3]) == Shown("um", 1e6)  # the tremor: um whatever its size
    assert shown("peak_tissue_force_n", [1e-7]) == Shown("mN", 1e3)  # only lengths


def test_the_tables_and_plots_of_a_small_length_share_um(tmp_path: Path) -> None:
    study = Study("loop", "loop.yaml", (Condition("a"), Condition("b")), ("overshoot_m",), (("a", "b"),))
    # a: 0.1, 0.3 um; b: 0.2, 0.6 um (an error row's NaN does not count)
    rows = [trial("a", 1, overshoot_m=1e-7), trial("a", 2, overshoot_m=3e-7)]
    rows += [trial("b", 1, overshoot_m=2e-7), trial("b", 2, overshoot_m=6e-7)]
    rows.append(trial("b", 3, "error", overshoot_m=math.nan) | {"message": "x"})
    summaries = summarize(rows, ["a", "b"], study.metrics)
    text = write_report(tmp_path, study, rows, summaries, compare(rows, study.comparisons, study.metrics))[
        0
    ].read_text()
    assert "### overshoot_m (um)" in text and "| a | 2 | 0.2 ± 0.1414 |" in text
    assert "| b - a | overshoot_m | 2 | 2 trials | 0.2 um |" in text  # b - a: 0.1 and 0.3 um
    assert main_table(study, summaries, rows).splitlines()[1].split() == ["condition", "overshoot_m", "[um]"]
    assert main_table(study, summaries).splitlines()[1].split() == ["condition", "overshoot_m", "[um]"]
    assert shown_in_rows("overshoot_m", rows) == Shown("um", 1e6)


def test_an_all_error_study_plots_without_a_legend_and_says_so(tmp_path: Path, monkeypatch) -> None:
    """Every trial failed: no "No artists with labels" warning, each plot says it is empty."""
    texts: dict[str, list[str]] = {}
    save = plots.save_figure

    def keep_texts(figure, path: Path) -> Path:
        texts[path.name] = [text.get_text() for axis in figure.axes for text in axis.texts]
        return save(figure, path)

    monkeypatch.setattr(plots, "save_figure", keep_texts)
    rows = [
        trial(c.name, 1, "error", tears=math.nan, peak_tissue_force_n=math.nan, **c.levels) | {"message": "x"}
        for c in PEEL_STUDY.conditions
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # matplotlib's legend warning is a UserWarning
        names = [c.name for c in PEEL_STUDY.conditions]
        write_report(tmp_path, PEEL_STUDY, rows, summarize(rows, names, PEEL_STUDY.metrics), [])
    assert texts["tears.png"] == ["no finished trials"]
    assert texts["plot1_rate_tears.png"] == ["no finished trials"] * 2  # a panel per angle
    assert texts["plot2_line_peak_tissue_force_n.png"] == ["no finished trials"]


def test_our_n_beside_the_seeds_is_sorted_as_numbers(tmp_path: Path) -> None:
    """10 trials with an error and 9 with a time: "9/10", not the strings' "10/9"."""
    rows = [trial("freehand", seed, path_error_mean_m=0.001, completion_s=20.0) for seed in range(1, 10)]
    rows.append(trial("freehand", 10, path_error_mean_m=0.001, completion_s=math.nan))
    summaries = summarize(rows, ["freehand", "guided"], PATH_STUDY.metrics)
    text = write_report(tmp_path, PATH_STUDY, rows, summaries, [])[0].read_text()
    assert "| 26.611 ± 1.863 | 20 ± 0 | 9/10 |" in text


def test_the_seeds_figures_that_are_no_table_sit_beside_ours_over_every_trial(tmp_path: Path) -> None:
    """A range and an "about" (the sinus's slides 57-58): ours over every ok trial with a value,
    least, mean and largest in the metric's shown unit: freehand 1, 1.5, 2 mm and guided 0.4,
    0.6, 0.5 mm (the failed trial left out) are least 0.4, mean 1.0, largest 2 mm of 6."""
    figures = SeedFigures(57, "M. Li et al.", (("error per trial", "about 1 mm", ("path_error_mean_m",)),))
    study = Study(**{**PATH_STUDY.__dict__, "seed_table": None, "seed_figures": figures})
    rows = path_rows()
    summaries = summarize(rows, ["freehand", "guided"], study.metrics)
    text = write_report(tmp_path, study, rows, summaries, [])[0].read_text()
    assert "## Beside the seed's figures (slide 57)" in text and "Source: M. Li et al.." in text
    assert "| error per trial | about 1 mm | path_error_mean_m [mm] | 0.4 | 1 | 2 | 6 |" in text
