"""The sinus boundary's safety promise (issue 16, "Done when"): with the anatomy boundary on, the
tool pushed as hard as the study pushes (4 N) toward the nearest wall (the floor) and along +x
(the study's deepest: past the true wall, the registered one lying beyond it there), under
the base session's registration error, never goes past the TRUE wall (`anatomy/clearance`) by
more than the registration's target error (its largest over the walls) plus the boundary's
margin. The same push without the boundary does go past it by more (the test can fail), and the
study's metrics read the trace as defined (docs/study_sinus_boundary.md)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import session_variant

from core.mesh import MeshQuery
from teleop.session import load_session, run_session
from teleop.session.anatomy import anatomy_clearance
from teleop.study.metrics import compute_metrics
from teleop.study.record import TrialRecord
from teleop.trace import read_trace

PUSH_N = 4.0  # the study's strongest push
DURATION_S = 0.35  # 0.1 s of hold, then the push (at 4 N the tool meets the floor within 0.2 s)
LATERAL_S = 0.8  # along +x the tool slides along the wall and crosses the true one after 0.7 s


def _nearest_wall(tmp_path) -> np.ndarray:
    """The unit direction from the tool's start tip to the nearest point of the true cavity."""
    config = load_session(session_variant(tmp_path, "sinus_boundary_push", {}, "start"))
    side = config.sim.build()
    try:
        tip = np.array(side.robot.tip_xyz())
    finally:
        side.world.close()
    gauge = anatomy_clearance(config.sim, config.sim.phantom_geometry())
    nearest, _ = MeshQuery(gauge.mesh).closest_triangle(tip)
    return (nearest - tip) / np.linalg.norm(nearest - tip)


def _run(
    tmp_path, direction, stem: str, boundary: bool = True, duration: float = DURATION_S
) -> tuple[dict, dict]:
    push = {"push": [float(v) for v in direction], "force": PUSH_N, "duration": duration - 0.1}
    changes = {"operator.script": [{"hold": 0.1}, push]}
    if not boundary:
        changes["controller.constraints"] = []
    config = load_session(session_variant(tmp_path, "sinus_boundary_push", changes, stem))
    trace = tmp_path / f"{stem}.rrd"
    summary = run_session(config, trace, duration=duration)
    return summary, read_trace(trace)


@pytest.fixture(scope="module")
def pushes(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("sinus")
    toward = _nearest_wall(tmp_path)
    return {
        "nearest": _run(tmp_path, toward, "nearest"),
        "lateral": _run(tmp_path, (1.0, 0.0, 0.0), "lateral", duration=LATERAL_S),
        "unguided": _run(tmp_path, toward, "unguided", boundary=False),
    }


@pytest.mark.parametrize("push", ["nearest", "lateral"])
def test_the_boundary_keeps_the_tool_within_the_registration_error_of_the_true_wall(pushes, push) -> None:
    summary, channels = pushes[push]
    margin = 0.0005  # the base session's phantom_boundary margin
    tre = summary["registration_tre_max_m"]
    assert 0.0 < tre < 0.001  # a registration with error, as stated
    true = channels["anatomy/clearance"][1][:, 0]
    known = channels["controller/clearance"][1][:, 0]
    assert np.nanmin(known) < margin + 0.0001  # the push reached the wall the controller knows
    assert true.min() >= -(tre + margin)


def test_without_the_boundary_the_same_push_goes_through_the_wall(pushes) -> None:
    summary, channels = pushes["unguided"]
    true = channels["anatomy/clearance"][1][:, 0]
    assert true.min() < -(summary["registration_tre_max_m"] + 0.0005)
    assert "controller/boundary_rows" not in channels


def test_the_study_metrics_read_the_trace(pushes, tmp_path) -> None:
    summary, channels = pushes["nearest"]
    config = load_session(session_variant(tmp_path, "sinus_boundary_push", {}, "metrics"))
    record = TrialRecord(channels, summary, (), config)
    names = [
        "true_clearance_min_m",
        "penetration_depth_m",
        "penetration_time_s",
        "boundary_rows_max",
        "boundary_time_mean_s",
    ]
    metrics = compute_metrics(names, record)
    true = channels["anatomy/clearance"][1][:, 0]
    assert metrics["true_clearance_min_m"] == true.min()
    assert metrics["penetration_depth_m"] == max(0.0, -true.min())
    assert metrics["penetration_time_s"] == pytest.approx(np.count_nonzero(true < 0) * 0.001)
    assert metrics["boundary_rows_max"] == channels["controller/boundary_rows"][1].max() >= 1
    assert metrics["boundary_time_mean_s"] == pytest.approx(
        channels["controller/boundary_us"][1].mean() * 1e-6
    )


def test_a_push_with_a_force_is_its_direction_scaled_to_it(tmp_path) -> None:
    """`{push: [dx, dy, dz], force: N}`: the direction (any length) scaled to N newtons; a force
    out of range is refused at its key."""
    from core.config import ConfigError

    script = [{"hold": 0.1}, {"push": [3.0, 0.0, -4.0], "force": 2.0, "duration": 0.5}]
    config = load_session(session_variant(tmp_path, "sinus_boundary_push", {"operator.script": script}))
    np.testing.assert_allclose(config.script.steps[1].force, [1.2, 0.0, -1.6], rtol=0, atol=1e-15)
    script[1]["force"] = -1.0
    with pytest.raises(ConfigError) as refused:
        load_session(session_variant(tmp_path, "sinus_boundary_push", {"operator.script": script}, "bad"))
    assert refused.value.key.endswith("force")
