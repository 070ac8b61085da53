"""`teleop report` on synthetic traces: which panels a trace's channels call for, and their figures
against values computed by hand."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from teleop import report
from teleop.cli import main
from teleop.trace import TraceRecorder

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
