"""The guided peeling studies (docs/study_strip_peel.md, docs/study_circular_peel.md): their
metrics' geometry (teleop/study/metrics_peel.py) by hand, the strip's front running off toward
the soft side, and a small circular study end to end with its outline plot."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from core.config import ConfigError
from sims.membrane import MembraneParams
from sims.membrane_steer import SteeringMembrane, SteerPath
from teleop.cli import main
from teleop.session import load_session
from teleop.study import metrics_peel
from teleop.study.config import load_study
from teleop.study.record import TrialRecord

ROOT = Path(__file__).resolve().parents[1]
DT = 1e-3


def test_kasa_fit_recovers_a_circle_and_the_outline_is_sampled_by_peeled_length() -> None:
    angle = np.linspace(0.3, 2.0, 40)
    points = np.column_stack((-0.0025 + 0.002 * np.cos(angle), 0.001 + 0.002 * np.sin(angle)))
    centre, radius = metrics_peel.fit_circle(points)
    assert centre == pytest.approx([-0.0025, 0.001], abs=1e-12) and radius == pytest.approx(0.002, rel=1e-9)
    # a front that waits (repeated rows) is one outline point: rows at u = 0, 0, 0, 5e-5, 1e-4
    peel = np.zeros((5, 9))
    peel[:, 0] = [0.0, 0.0, 0.0, 5e-5, 1e-4]
    peel[:, 5] = [0.0, 0.0, 0.0, 5e-5, 1e-4]
    assert metrics_peel.outline(peel)[:, 0].tolist() == [0.0, 5e-5, 1e-4]


def _spec(soft, hard: float = 0.004, weak: float = 0.001):
    class Spec:  # a membrane spec's two fields the metric reads
        path = SteerPath(np.zeros(3), np.array([1.0, 0.0, 0.0]))
        params = MembraneParams(adhesion_hard=hard, adhesion_soft=weak, soft_direction=soft)

    return Spec


def test_the_soft_side_is_where_the_least_resistance_axis_leans() -> None:
    # Heading +x, n = z x h = +y. The soft axis (0.8, -0.6) leans to -y going forward; its
    # negation is the same material (G_c goes with sin^2 phi): the same side.
    assert metrics_peel.soft_side(_spec((0.8, -0.6, 0.0))).tolist() == [0.0, -1.0, 0.0]
    assert metrics_peel.soft_side(_spec((-0.8, 0.6, 0.0))).tolist() == [0.0, -1.0, 0.0]
    # hard < soft: least resistance across s, along z x s = (0.6, 0.8): the +y side
    assert metrics_peel.soft_side(_spec((0.8, -0.6, 0.0), hard=0.001, weak=0.004)).tolist() == [0.0, 1.0, 0.0]
    # no side: the axis along or across the heading, or isotropic
    assert metrics_peel.soft_side(_spec((1.0, 0.0, 0.0))) is None
    assert metrics_peel.soft_side(_spec((0.0, 1.0, 0.0))) is None
    assert metrics_peel.soft_side(_spec((0.8, -0.6, 0.0), hard=0.002, weak=0.002)) is None


def _record(session: str, peel: np.ndarray, ticks, tip=None) -> TrialRecord:
    config = load_session(ROOT / "configs" / "sessions" / f"{session}.yaml")
    channels = {"tissue/peel": (np.asarray(ticks, dtype=np.int64), peel)}
    if tip is not None:
        channels["tip/position"] = (np.asarray(tip[0], dtype=np.int64), np.asarray(tip[1], dtype=float))
    return TrialRecord(channels, {}, (), config)


def _peel_rows(length, x, y) -> np.ndarray:
    peel = np.zeros((len(length), 9))
    peel[:, 0], peel[:, 5], peel[:, 6], peel[:, 7] = length, x, y, 0.139
    return peel


def test_the_strip_metrics_by_hand() -> None:
    # The strip's front starts at (1, 0) mm heading +x, its soft side +y. Peeled lengths 0, 2, 4
    # mm at ticks 1000, 2000, 3000 (u = 0 also at tick 500).
    ticks = [500, 1000, 2000, 3000]
    peel = _peel_rows([0.0, 0.0, 0.002, 0.004], [0.001, 0.001, 0.0028, 0.0046], [0.0, 0.0, 0.001, 0.002])
    tip = ([500, 1000, 2000, 3000], [[0, 0, 0.14], [0, 0, 0.14], [-1e-3, 4e-4, 0.14], [-2e-3, 1e-3, 0.14]])
    record = _record("guided_strip_peel", peel, ticks, tip)
    # u = 3 mm halfway between rows 2 and 3: the front's y 1.5 mm, at tick 2500; the tip's y there 0.7 mm
    assert metrics_peel.front_lateral_deviation(record) == pytest.approx(0.0015, abs=1e-15)
    assert metrics_peel.tip_lateral_deviation(record) == pytest.approx(0.0007, abs=1e-15)
    # the first u > 0 at tick 2000, the first u >= 3 mm at tick 3000: 1 s
    assert metrics_peel.time_to_peel(record) == pytest.approx(1.0, abs=1e-12)
    short = _record("guided_strip_peel", peel[:3], ticks[:3], tip)  # 2 mm: never reached
    assert math.isnan(metrics_peel.front_lateral_deviation(short))
    assert math.isnan(metrics_peel.tip_lateral_deviation(short))
    assert math.isnan(metrics_peel.time_to_peel(short))


def test_the_outline_metrics_by_hand() -> None:
    # The intended circle: radius 2.5 mm about (-2.5, 0) mm. The edge: K points at radius
    # r + delta sin(theta_k), theta_k = 2 pi k / K, r = 2.5 mm + eps, one per outline step.
    # Their distances' mean is r (sum sin = 0) and sample SD delta sqrt(K / (2 (K - 1))).
    # (The centre and radius as fitted to the session's points, printed to 0.1 um: within 1e-8 m.)
    k, eps, delta = 40, -2e-4, 1e-4
    theta = 2.0 * np.pi * np.arange(k) / k
    record = _record("guided_circular_peel", _peel_rows([0.0], 0.0, 0.0), [0])
    (cx, cy), intended = metrics_peel.intended_circle(record)
    assert (cx, cy, intended) == pytest.approx((-0.0025, 0.0, 0.0025), abs=1e-8)
    radius = intended + eps + delta * np.sin(theta)
    x, y = cx + radius * np.cos(theta), cy + radius * np.sin(theta)
    peel = _peel_rows(np.arange(k) * metrics_peel.OUTLINE_STEP_M, x, y)
    record = _record("guided_circular_peel", peel, np.arange(k) * 10)
    assert metrics_peel.outline_radius_sd(record) == pytest.approx(
        delta * math.sqrt(k / (2 * (k - 1))), rel=1e-9
    )
    assert metrics_peel.outline_radius_error(record) == pytest.approx(eps, abs=1e-12)


def test_collinear_points_fit_no_circle() -> None:
    centre, radius = metrics_peel.fit_circle(np.array([[0.0, 0.0], [1e-3, 1e-3], [2e-3, 2e-3], [3e-3, 3e-3]]))
    assert np.isnan(centre).all() and math.isnan(radius)


def test_a_strip_pulled_along_its_centreline_runs_off_toward_the_soft_side() -> None:
    # Soft axis 30 degrees off +x, G_c w 1 mN along it and 4 mN across; pulled back over the bare
    # centreline at 45 degrees. Straight on, G_c w = 1.75 mN; the front turns toward +y, where
    # it is lower, and past the soft axis (a pull behind the front pushes it off the line).
    soft = (math.cos(math.radians(30)), math.sin(math.radians(30)), 0.0)
    params = MembraneParams(
        adhesion_hard=0.004, adhesion_soft=0.001, soft_direction=soft, tensile_strength=0.009
    )
    grasp = np.array([-0.001, 0.0, 0.001])
    membrane = SteeringMembrane(params, SteerPath(np.zeros(3), np.array([1.0, 0.0, 0.0])), grasp)
    tip, velocity = grasp.copy(), np.array([-2e-4, 0.0, 2e-4])
    for _ in range(12_000):
        tip = tip + velocity * DT
        membrane.force_on_tool(tip, np.zeros(3), DT)
    assert membrane.peeled_length > 1e-3 and not membrane.torn
    assert membrane.front[1] > 0.2 * membrane.peeled_length
    assert math.radians(20) < membrane.path.heading < math.radians(60)


def test_a_small_circular_study_measures_and_draws_the_outline(tmp_path: Path) -> None:
    # The shipped session's front first moves at ~5.5 s: here the hold is 0.1 s, the trace 1.6
    # mm/s and G_c w 1 mN (not 4), so it moves from ~2.6 s, within the study's 3.5 s (same path).
    fast = {
        "scaling.local_minimization.sensitivity": 1.0,
        "operator.script.0.hold": 0.1,
        "operator.script.1.speed": 0.0016,
        "sim.tissue.adhesion_hard": 0.001,
        "sim.tissue.adhesion_soft": 0.001,
    }
    study = {
        "study": {
            "name": "circular_small",
            "base": str(ROOT / "configs/sessions/guided_circular_peel.yaml"),
            "trials": 1,
            "duration": 3.5,
        },
        "factors": {"sensitivity": {"1": {"set": fast}}},
        "metrics": ["outline_radius_sd_m", "outline_radius_error_m", "front_lateral_deviation_m"],
        "plots": [{"kind": "outline", "metric": "outline_radius_sd_m", "x": "sensitivity"}],
    }
    path = tmp_path / "circular_small.yaml"
    path.write_text(yaml.safe_dump(study))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1"]) == 0
    plot = out / "plot1_outline_outline_radius_sd_m.png"
    assert plot.stat().st_size > 15_000  # a drawn panel, not an empty figure
    import pyarrow.parquet as pq

    rows = [pq.read_table(f).to_pylist()[0] for f in sorted((out / "trials").glob("*.parquet"))]
    assert len(rows) == 1
    (row,) = rows
    assert row["status"] == "ok" and row["outline_radius_sd_m"] > 0.0
    assert row["outline_radius_error_m"] < 0.0  # the front starts on the circle and cuts inside it
    assert math.isnan(row["front_lateral_deviation_m"])  # isotropic: no side of least resistance
    summary = json.loads((out / "summary.json").read_text())["summaries"]["sensitivity=1"]
    assert summary["outline_radius_sd_m"]["n"] == 1
    assert summary["outline_radius_sd_m"]["mean"] == row["outline_radius_sd_m"]  # one trial: its value


def _outline_study(tmp_path: Path, base: str, **plot) -> Path:
    study = {
        "study": {"name": "outline_check", "base": str(ROOT / "configs/sessions" / base), "trials": 1},
        "factors": {"alpha": {"0.002": {"set": {"scaling.admittance.alpha": 0.002}}}},
        "metrics": ["peeled_length_m"],
        "plots": [{"kind": "outline", "metric": "peeled_length_m", "x": "alpha", **plot}],
    }
    path = tmp_path / "outline_check.yaml"
    path.write_text(yaml.safe_dump(study))
    return path


def test_an_outline_plot_is_refused_at_load_when_it_cannot_be_drawn(tmp_path: Path) -> None:
    # A line front (the shipped membrane peel) has no steering front to draw: refused before any
    # trial runs, naming the plot and the condition; and a hue or facet on an outline plot.
    with pytest.raises(ConfigError, match=r"plots\[0\]\.kind.*alpha=0\.002.*steering front"):
        load_study(_outline_study(tmp_path, "membrane_peel.yaml"))
    with pytest.raises(ConfigError, match=r"plots\[0\]\.hue.*none on an outline plot"):
        load_study(_outline_study(tmp_path, "guided_strip_peel.yaml", hue="alpha"))
    assert main(["check", str(_outline_study(tmp_path, "membrane_peel.yaml"))]) != 0
    assert load_study(_outline_study(tmp_path, "guided_strip_peel.yaml")).plots[0].kind == "outline"


def test_the_outline_panel_notes_a_trace_without_a_steering_front(monkeypatch) -> None:
    import matplotlib.pyplot as plt

    import teleop.trace
    from teleop.study import plots_peel

    # a kept trace with the tip's track but no `tissue/peel` (read_trace's form)
    monkeypatch.setattr(
        teleop.trace, "read_trace", lambda path: {"tip/position": (np.zeros(2), np.zeros((2, 3)))}
    )
    figure, axis = plt.subplots()
    try:
        assert plots_peel._panel(axis, {"trace": "x.rrd"}, None) is False
        assert [t.get_text() for t in axis.texts] == ["no steering front"]
    finally:
        plt.close(figure)
