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

from sims.membrane import MembraneParams
from sims.membrane_steer import SteeringMembrane, SteerPath
from teleop.cli import main
from teleop.study import metrics_peel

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


def test_the_soft_side_is_the_side_the_soft_direction_points_to() -> None:
    class Spec:  # a membrane spec's two fields the metric reads
        path = SteerPath(np.zeros(3), np.array([1.0, 0.0, 0.0]))
        params = MembraneParams(soft_direction=(0.8, -0.6, 0.0))

    assert metrics_peel.soft_side(Spec).tolist() == [0.0, -1.0, 0.0]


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
    study = {
        "study": {
            "name": "circular_small",
            "base": str(ROOT / "configs/sessions/guided_circular_peel.yaml"),
            "trials": 1,
        },
        "factors": {"sensitivity": {"1": {"set": {"scaling.local_minimization.sensitivity": 1.0}}}},
        "metrics": ["outline_radius_sd_m", "outline_radius_error_m", "front_lateral_deviation_m"],
        "plots": [{"kind": "outline", "metric": "outline_radius_sd_m", "x": "sensitivity"}],
    }
    study["study"]["duration"] = 8.0  # the flap loads for about 7 s, then the front moves
    path = tmp_path / "circular_small.yaml"
    path.write_text(yaml.safe_dump(study))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    text = json.dumps(summary)
    assert "outline_radius_sd_m" in text
    plot = out / "plot1_outline_outline_radius_sd_m.png"
    assert plot.stat().st_size > 15_000  # a drawn panel, not an empty figure
    import pyarrow.parquet as pq

    rows = [pq.read_table(f).to_pylist()[0] for f in sorted((out / "trials").glob("*.parquet"))]
    assert len(rows) == 1
    for row in rows:
        assert row["status"] == "ok" and row["outline_radius_sd_m"] > 0.0
        assert math.isfinite(row["outline_radius_error_m"])
        assert row["outline_radius_error_m"] < 0.0  # the front starts on the circle and cuts inside it
