"""`teleop report` on synthetic traces: which panels a trace's channels call for, and their figures
against values computed by hand."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from teleop import report
from teleop.cli import main
from teleop.trace import TraceRecorder, read_session_name

TICKS = 8


def write_trace(path: Path, channels: dict[str, list | np.ndarray], events: tuple = ()) -> Path:
    """A trace of `TICKS` ticks with the given channels (each (TICKS, k) or a column of TICKS)."""
    recorder = TraceRecorder(path, TICKS, 0.001)
    for entity, values in channels.items():
        values = np.asarray(values, dtype=float).reshape(TICKS, -1)
        recorder.channel(entity, values.shape[1])[:] = values
    for tick, text in events:
        recorder.event(tick, text)
    return recorder.close(TICKS)


FORCE = np.zeros((TICKS, 3))
FORCE[5] = (0.003, 0.004, 0.0)  # |F| = 5 mN, the peak
LIMIT = np.full(TICKS, 0.007)
# Each kind of session, by the channels it records beyond the tissue force and the limit.
KINDS = {
    "free space": ({}, {"tissue_force"}),
    "membrane": ({"tissue/peel": np.zeros((TICKS, 4))}, {"tissue_force", "peel"}),
    "slab": ({"tissue/contact": np.zeros((TICKS, 2))}, {"tissue_force", "contact"}),
    "path tracing": ({"task/path_distance": np.zeros(TICKS)}, {"tissue_force", "path_distance"}),
    "sinus": ({"controller/clearance": np.ones(TICKS)}, {"tissue_force", "clearance"}),
    "teleoperation": (
        {
            "tissue/contact": np.zeros((TICKS, 2)),
            "master/position": np.zeros((TICKS, 3)),
            "master/feedback_force": np.zeros((TICKS, 3)),
            "mapping/slave_in_master": np.zeros((TICKS, 3)),
        },
        {"tissue_force", "contact", "master"},
    ),
    # The master panel needs all three of its channels: without the mapped slave, none.
    "master without the mapped slave": (
        {"master/position": np.zeros((TICKS, 3)), "master/feedback_force": np.zeros((TICKS, 3))},
        {"tissue_force"},
    ),
}


@pytest.mark.parametrize("kind", KINDS)
def test_the_channels_present_choose_the_panels(kind: str, tmp_path: Path) -> None:
    extra, expected = KINDS[kind]
    path = write_trace(tmp_path / "t.rrd", {"tissue/force": FORCE, "scaling/force_limit": LIMIT, **extra})
    files = report.write_report(path, tmp_path / "out")
    assert {file.name.removeprefix("out_").removesuffix(".png") for file in files} == expected
    assert all(file.read_bytes().startswith(b"\x89PNG") for file in files)


def test_tissue_force_peak_and_the_limit_line(tmp_path: Path) -> None:
    path = write_trace(tmp_path / "t.rrd", {"tissue/force": FORCE, "scaling/force_limit": LIMIT})
    trace = report.load(path)
    summary = report.summary_of(trace)
    assert summary["ticks"] == TICKS and summary["events"] == 0
    assert summary["peak_tissue_force_n"] == pytest.approx(0.005, rel=1e-12)
    assert summary["tip_force_limit_n"] == 0.007
    figure = Figure()
    report.draw_tissue_force(trace, figure)
    limit_lines = [line for line in figure.axes[0].lines if line.get_label() == "limit 7 mN"]
    assert len(limit_lines) == 1
    np.testing.assert_allclose(limit_lines[0].get_ydata(), [7.0, 7.0])  # mN, across the plot


def test_a_session_without_limiting_has_no_limit_line(tmp_path: Path) -> None:
    path = write_trace(
        tmp_path / "t.rrd", {"tissue/force": FORCE, "scaling/force_limit": np.full(TICKS, np.nan)}
    )
    trace = report.load(path)
    assert report.summary_of(trace)["tip_force_limit_n"] is None
    figure = Figure()
    report.draw_tissue_force(trace, figure)
    assert [line.get_label() for line in figure.axes[0].lines] == ["true tissue |F|"]


def test_path_distance_mean_sd_and_max_skip_nan(tmp_path: Path) -> None:
    distance = np.array([1.0, 2.0, 3.0, 4.0, 1.0, 2.0, 3.0, 4.0]) * 1e-3
    distance[[2, 6]] = np.nan  # two ticks not computed: the samples are 1, 2, 4, 1, 2, 4 mm
    summary = report.summarize(
        write_trace(tmp_path / "t.rrd", {"tissue/force": FORCE, "task/path_distance": distance})
    )
    # 1, 2, 4 twice: mean 7/3 mm; deviations -4/3, -1/3, 5/3 mm; variance (16 + 1 + 25) / 27 = 14/9.
    assert summary["path_distance_mean_m"] == pytest.approx(7 / 3 * 1e-3, rel=1e-12)
    assert summary["path_distance_sd_m"] == pytest.approx(math.sqrt(14 / 9) * 1e-3, rel=1e-12)
    assert summary["path_distance_max_m"] == pytest.approx(4e-3, rel=1e-12)


def test_peel_contact_clearance_and_master_figures(tmp_path: Path) -> None:
    peel = np.zeros((TICKS, 4))
    peel[:, 0] = np.linspace(0.0, 0.007, TICKS)  # peeled length to 7 mm
    peel[:, 1] = peel[:, 0] * 0.002  # a 2 mm wide flap
    peel[3, 2] = 0.0045  # the tension's peak
    peel[6:, 3] = 1.0  # one tear
    contact = np.zeros((TICKS, 2))
    contact[4] = (0.0004, 0.012)
    clearance = np.array([3.0, 2.0, 0.5, 0.7, np.nan, 1.0, 2.0, 3.0]) * 1e-3
    master = np.zeros((TICKS, 3))
    slave = np.zeros((TICKS, 3))
    slave[2] = (0.0, 0.003, 0.004)  # 5 mm from the master on one tick: mean 5/8 mm
    feedback = np.zeros((TICKS, 3))
    feedback[7] = (1.2, 0.0, -0.5)  # 1.3 N
    channels = {
        "tissue/force": FORCE,
        "tissue/peel": peel,
        "tissue/contact": contact,
        "controller/clearance": clearance,
        "master/position": master,
        "mapping/slave_in_master": slave,
        "master/feedback_force": feedback,
    }
    summary = report.summarize(write_trace(tmp_path / "t.rrd", channels))
    expected = {
        "peeled_length_m": 0.007,
        "peeled_area_m2": 0.007 * 0.002,
        "peak_tension_n": 0.0045,
        "max_contact_depth_m": 0.0004,
        "peak_contact_force_n": 0.012,
        "min_clearance_m": 0.0005,
        "mean_clearance_m": (3.0 + 2.0 + 0.5 + 0.7 + 1.0 + 2.0 + 3.0) / 7 * 1e-3,
        "master_slave_gap_max_m": 0.005,
        "master_slave_gap_mean_m": 0.005 / TICKS,
        "peak_feedback_force_n": 1.3,
    }
    assert {key: summary[key] for key in expected} == pytest.approx(expected, rel=1e-12)
    assert summary["tears"] == 1 and isinstance(summary["tears"], int)


def test_a_tissue_record_without_samples_reports_none_not_nan(tmp_path: Path, capsys) -> None:
    """Bug 2: a session without a membrane left an all-NaN tissue record, and the report failed
    ("cannot convert float NaN to integer"); a slab's depth was reported as peeled length."""
    nan = np.full((TICKS, 4), np.nan)
    path = write_trace(tmp_path / "t.rrd", {"tissue/force": FORCE, "tissue/state": nan, "tissue/peel": nan})
    assert main(["report", str(path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out, parse_constant=lambda name: pytest.fail(name))
    assert summary["tears"] is None and summary["peeled_length_m"] is None
    slab = write_trace(tmp_path / "slab.rrd", {"tissue/force": FORCE, "tissue/contact": np.zeros((TICKS, 2))})
    assert "peeled_length_m" not in report.summarize(slab)


def test_cli_report_prints_the_figures_and_the_plots(tmp_path: Path, capsys) -> None:
    channels = {
        "tissue/force": FORCE,
        "scaling/force_limit": LIMIT,
        "task/path_distance": np.full(TICKS, 0.003),
    }
    path = write_trace(tmp_path / "run.rrd", channels, events=((2, "fault"),))
    assert main(["report", str(path), "--json", "--out", str(tmp_path / "plots" / "run")]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["events"] == 1 and summary["path_distance_sd_m"] == 0.0
    assert summary["plots"] == [
        str(tmp_path / "plots" / f"run_{name}.png") for name in ("tissue_force", "path_distance")
    ]


def test_a_recording_with_nothing_of_ours_is_a_clear_error(tmp_path: Path, capsys) -> None:
    recorder = TraceRecorder(tmp_path / "empty.rrd", 0, 0.001, names={"other/thing": ["a"]})
    recorder.channel("other/thing", 1)  # a recording with only a static series name in it
    empty = recorder.close(0)
    assert main(["report", str(empty)]) == 1
    assert f"{empty}: not a readable vfteleop trace (no channels and no events)" in capsys.readouterr().err


def long_trace(events: list[tuple[int, str]], ticks: int = 12000, session: str | None = None) -> report.Trace:
    """A `ticks`-long trace (1 kHz) of a tissue force and a limit, with the given events."""
    index = np.arange(ticks)
    force = np.zeros((ticks, 3))
    force[:, 2] = 0.001 * np.sin(index * 0.001)
    channels = {"tissue/force": (index, force), "scaling/force_limit": (index, np.full((ticks, 1), 0.02))}
    return report.Trace(Path("t.rrd"), channels, events, session=session)


def drawn(draw, trace: report.Trace, size: tuple[float, float]) -> Figure:
    """A figure drawn as `report.plot` draws it (laid out, rendered)."""
    figure = Figure(figsize=size)
    FigureCanvasAgg(figure)
    draw(trace, figure)
    figure.tight_layout()
    figure.canvas.draw()
    return figure


# The surface-following session's events (ticks 0, 3 and 2003 overlapped), a burst of 12
# events 30 ms apart, two on one tick and one on the last tick.
CROWDED = [(0, "engaged: start poses captured"), (3, "start-up gate open: forces ramp in")]
CROWDED += [(2003, "force ramp done"), (3655, "clutch pressed: slave holds"), (3955, "engaged")]
CROWDED += [(6000 + 30 * k, f"fault {k}") for k in range(12)] + [(9000, "a"), (9000, "b"), (11999, "end")]


@pytest.mark.parametrize("width", [9.0, 6.0])
def test_event_labels_the_list_the_title_and_the_legend_never_overlap(width: float) -> None:
    figure = drawn(report.draw_tissue_force, long_trace(CROWDED), (width, 4.5))
    axis = figure.axes[0]
    texts = [*axis.texts, *figure.axes[1].texts, axis.title]
    boxes = [text.get_window_extent() for text in texts] + [axis.get_legend().get_window_extent()]
    for first in range(len(boxes)):
        for second in range(first + 1, len(boxes)):
            assert not boxes[first].overlaps(boxes[second]), (texts + ["legend"])[
                first : second + 1 : second - first
            ]
    assert not axis.get_legend().get_window_extent().overlaps(axis.get_window_extent())  # off the data
    # Every event is numbered once: the labels' ranges cover 1..n in order.
    numbers = []
    for text in axis.texts:
        first, _, last = text.get_text().partition("-")
        numbers += range(int(first), int(last or first) + 1)
    assert numbers == list(range(1, len(CROWDED) + 1))
    listed = "\n".join(text.get_text() for text in figure.axes[1].texts)
    assert " 3   2.003 s  force ramp done" in listed and "11.999 s  end" in listed


def test_event_labels_merge_events_on_one_line_and_stagger_close_ones() -> None:
    # 7 in of axis (504 pt) for 12 s: 3 ms apart is 0.13 pt (< 4 pt, one label); 2.003 s is 84 pt on.
    assert report.event_labels(np.array([0.0, 0.003, 2.003]), (0.0, 12.0), 7.0) == [
        (0.0, "1-2", 0),
        (2.003, "3", 0),
    ]
    # 0.1 s is 4.2 pt: two labels, each 0.7 * 7 + 4 = 8.9 pt wide, would touch: the second goes up.
    assert report.event_labels(np.array([0.0, 0.1, 2.0]), (0.0, 12.0), 7.0) == [
        (0.0, "1", 0),
        (0.1, "2", 1),
        (2.0, "3", 0),
    ]


def test_the_session_name_is_recorded_and_titles_the_force_panel(tmp_path: Path) -> None:
    recorder = TraceRecorder(tmp_path / "mp.rrd", TICKS, 0.001, session="membrane_peel")
    recorder.channel("tissue/force", 3)[:] = FORCE
    trace = report.load(recorder.close(TICKS))
    assert read_session_name(trace.path) == trace.session == "membrane_peel"
    figure = Figure()
    report.draw_tissue_force(trace, figure)
    assert figure.axes[0].get_title() == "Tissue force: membrane_peel"
    unnamed = report.load(write_trace(tmp_path / "mp2.rrd", {"tissue/force": FORCE}))
    assert unnamed.session is None and read_session_name(unnamed.path) is None
    figure = Figure()
    report.draw_tissue_force(unnamed, figure)
    assert figure.axes[0].get_title() == "Tissue force"  # not the file's stem "mp2"
    with pytest.raises(ValueError, match="session name ''"):
        TraceRecorder(tmp_path / "bad.rrd", TICKS, 0.001, session="")


def teleop_trace(master: np.ndarray, slave: np.ndarray, slave_ticks: np.ndarray) -> report.Trace:
    ticks = np.arange(len(master))
    channels = {
        "master/position": (ticks, master),
        "mapping/slave_in_master": (slave_ticks, slave),
        "master/feedback_force": (ticks, np.zeros_like(master)),
    }
    return report.Trace(Path("t.rrd"), channels, [])


def test_the_gap_is_the_distance_master_to_slave_on_the_ticks_both_have() -> None:
    rng = np.random.default_rng(3)
    master, slave = rng.normal(size=(50, 3)) * 1e-4, rng.normal(size=(50, 3)) * 1e-4
    time, gap = report.master_slave_gap(teleop_trace(master, slave, np.arange(50)))
    np.testing.assert_array_equal(time, np.arange(50) * 0.001)
    np.testing.assert_allclose(gap, np.sqrt(((master - slave) ** 2).sum(axis=1)), rtol=1e-12)
    # The slave recorded on the even ticks only: the gap on those, each against its own master row.
    time, gap = report.master_slave_gap(teleop_trace(master, slave[::2], np.arange(0, 50, 2)))
    np.testing.assert_array_equal(time, np.arange(0, 50, 2) * 0.001)
    np.testing.assert_allclose(gap, np.linalg.norm(master[::2] - slave[::2], axis=1), rtol=1e-12)


@pytest.mark.parametrize(("offset", "unit", "factor"), [(0.0009, "um", 1e6), (0.0011, "mm", 1e3)])
def test_the_gap_row_plots_the_gap_in_the_unit_its_size_calls_for(offset, unit, factor) -> None:
    master = np.zeros((20, 3))
    slave = np.zeros((20, 3))
    slave[:, 1] = np.linspace(0.0, offset, 20)  # the gap grows to `offset` (m)
    figure = drawn(report.draw_master, teleop_trace(master, slave, np.arange(20)), (9, 7.5))
    gap_axis = figure.axes[1]
    assert gap_axis.get_ylabel() == f"gap [{unit}]"
    np.testing.assert_allclose(gap_axis.lines[0].get_ydata(), np.linspace(0.0, offset, 20) * factor)
    for axis in figure.axes:  # every legend right of its plot
        assert not axis.get_legend().get_window_extent().overlaps(axis.get_window_extent())


def test_the_clearance_minimum_is_labelled_with_its_value_and_time() -> None:
    clearance = np.array([2.0, 1.0, 0.5004, 0.5, 0.5001, np.nan, 0.6, 0.9]) * 1e-3
    ticks = np.arange(len(clearance))
    trace = report.Trace(Path("t.rrd"), {"controller/clearance": (ticks, clearance[:, None])}, [])
    figure = Figure()
    report.draw_clearance(trace, figure)
    (label,) = figure.axes[0].texts
    assert label.get_text() == "min 0.500 mm at 0.003 s"
    assert label.xy == pytest.approx((0.003, 0.5))


@pytest.mark.parametrize(
    ("moved", "xlabel"), [(0.9e-6, "time [s]"), (1.1e-6, "peel front displacement [mm]")]
)
def test_before_the_front_moves_1_um_the_peel_panel_shows_tension_in_time(moved, xlabel) -> None:
    peel = np.zeros((TICKS, 4))
    peel[:, 0] = np.linspace(0.0, moved, TICKS)
    peel[:, 2] = np.linspace(0.0, 0.003, TICKS)  # tension to 3 mN
    trace = report.Trace(Path("t.rrd"), {"tissue/peel": (np.arange(TICKS), peel)}, [])
    figure = Figure()
    report.draw_peel(trace, figure)
    axis = figure.axes[0]
    assert axis.get_xlabel() == xlabel
    assert ("no peel yet" in axis.get_title()) == (moved < 1e-6)
    expected_x = np.arange(TICKS) * 0.001 if moved < 1e-6 else peel[:, 0] * 1e3
    np.testing.assert_allclose(axis.lines[0].get_xdata(), expected_x)
    np.testing.assert_allclose(axis.lines[0].get_ydata(), peel[:, 2] * 1e3)
