"""The sinus boundary's safety promise (issue 16, "Done when"): with the anatomy boundary on, the
tool pushed as hard as the study pushes (4 N) toward the nearest wall (the floor), along +x
(the registered wall lying beyond the true one there) and along -x (where the shaft, 31 mm up,
meets the roof beside the port: the case a boundary over only the shaft's first 30 mm, and a
controller's model closed at the port, let 0.686 mm past the true wall), under the base
session's registration error, keeps the shaft's SURFACE (`anatomy/clearance`) within

    margin - r - TRE_max - (v_max + d_in w_max) T

of the TRUE wall, i.e. about -0.26 mm (0.5 - 0.45 - 0.222 - 0.085 mm). Why each term: the
boundary's rows hold each point of the shaft's AXIS (each sample's segment: its row is written
where the segment is nearest the plane) `margin` off the wall the controller knows; the
shaft's surface is r (its radius) nearer; the known wall lies within TRE_max (the
registration's largest error over the walls) of the true one; and the rows are written for the
pose measured at the cycle, while between two cycles the robot moves one step, which the speed
bound caps at v_max T for the tip and at (v_max + d w_max) T for a shaft point d behind it
(T the control period, 1 ms; v_max 0.05 m/s, w_max 1 rad/s: sim.max_tip_speed,
max_tip_angular_speed), d_in the longest shaft inside the cavity (from its floor to the port's
plane, 35 mm). The same push without the boundary does go past it by more (the test can fail),
and the study's metrics read the trace as defined (docs/study_sinus_boundary.md)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import session_variant

from core.mesh import MeshQuery
from teleop.session import load_session, run_session
from teleop.session.anatomy import anatomy_clearance, tool_axis
from teleop.session.config import TICK_S
from teleop.study.metrics import compute_metrics
from teleop.study.record import TrialRecord
from teleop.trace import read_trace

PUSH_N = 4.0  # the study's strongest push
DURATION_S = 0.35  # 0.1 s of hold, then the push (at 4 N the tool meets the floor within 0.2 s)
LATERAL_S = 0.8  # along +x the tool slides along the wall and crosses the true one after 0.7 s
PORT_SIDE_S = 0.85  # along -x the shaft meets the roof beside the port after 0.75 s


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
        "port side": _run(tmp_path, (-1.0, 0.0, 0.0), "port_side", duration=PORT_SIDE_S),
        "unguided": _run(tmp_path, toward, "unguided", boundary=False),
    }


def _allowed_depth(config) -> float:
    """margin - r - (v_max + d_in w_max) T (m; the module's docstring), without the TRE: the
    shaft surface's least true clearance the boundary promises, plus the registration's error."""
    (boundary,) = [c for c in config.controller.constraints if getattr(c, "kind", "") == "phantom_boundary"]
    sim = config.sim
    port = sim.phantom.port
    axis = np.asarray(port.axis) / np.linalg.norm(port.axis)
    inside = float(np.asarray(port.point) @ axis - (sim.phantom_geometry()["vertices"] @ axis).min())
    step = (sim.max_tip_speed + inside * sim.max_tip_angular_speed) * TICK_S * config.control_every
    return boundary.params["margin"] - sim.tool.shaft_diameter / 2 - step


@pytest.mark.parametrize("push", ["nearest", "lateral", "port side"])
def test_the_boundary_keeps_the_shaft_within_the_registration_error_of_the_true_wall(
    pushes, push, tmp_path
) -> None:
    summary, channels = pushes[push]
    config = load_session(session_variant(tmp_path, "sinus_boundary_push", {}, "bound"))
    margin = 0.0005  # the base session's phantom_boundary margin
    tre = summary["registration_tre_max_m"]
    assert 0.0 < tre < 0.001  # a registration with error, as stated
    allowed = _allowed_depth(config)
    assert -0.0001 < allowed < 0.0  # 0.05 mm - 0.085 mm, by the figures in the docstring
    true = channels["anatomy/clearance"][1][:, 0]
    known = channels["controller/clearance"][1][:, 0]
    assert np.nanmin(known) < margin + 0.0001  # the push reached the wall the controller knows
    assert true.min() >= allowed - tre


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


def test_a_boundary_shorter_than_the_shaft_is_refused_at_its_key(tmp_path) -> None:
    """A boundary over 30 mm of the 60 mm shaft would leave the rest unguarded inside the
    cavity: refused at load, naming the key, the value and the shaft's length."""
    from core.config import ConfigError

    walls = {"kind": "phantom_boundary", "name": "walls", "shaft_length": 0.03}
    with pytest.raises(ConfigError) as refused:
        load_session(session_variant(tmp_path, "sinus_boundary_push", {"controller.constraints": [walls]}))
    assert refused.value.key == "controller.constraints[0].shaft_length"
    assert "0.06 m" in str(refused.value)


RAISED_M = 0.010  # the cavity (and its port) 10 mm lower: the shaft's band through the rim nearer the tip
RIM_S = 1.0  # along +x the shaft reaches the rim of the opening after about 0.75 s


def _above_cut_clearance(config, channels, every: int = 10) -> float:
    """The least distance (m) from the shaft's axis points above the port's plane (every 0.5 mm,
    every `every` ticks) to the TRUE cavity mesh, minus the shaft's radius: the rim of the
    opening, which `anatomy/clearance` does not walk (above the cut it has coal's capsule
    distance only, <= 0 on any touch, so a shaft through the rim reads about 0 there)."""
    gauge = anatomy_clearance(config.sim, config.sim.phantom_geometry())
    query = MeshQuery(gauge.mesh)
    port = config.sim.phantom.port
    point, axis = np.asarray(port.point, dtype=float), np.asarray(port.axis, dtype=float)
    tips, rotations = channels["tip/position"][1], channels["tip/rotation_xyzw"][1]
    least = np.inf
    for tip, rotation in zip(tips[::every], rotations[::every], strict=True):
        shaft = tip - np.arange(0.0, config.sim.tool.shaft_length + 1e-9, 0.0005)[:, None] * tool_axis(
            tuple(rotation)
        )
        for p in shaft[(shaft - point) @ axis > 0.0]:
            least = min(least, float(np.linalg.norm(p - query.closest_triangle(p)[0])))
    return least - config.sim.tool.shaft_diameter / 2


def test_a_sideways_push_keeps_the_shaft_off_the_rim_of_the_opening(tmp_path) -> None:
    """The port's plane (the controller's cut) lies 7.4 mm below the top of the roof around the
    opening: the shaft in that band meets the opening's rim, where the mesh gives no row (past
    the cut). The band's cylinder rows (MeshBoundary's `port_radius`) hold the shaft's axis
    within R - margin of the port's axis. Tool raised 10 mm in the cavity, pushed at 4 N along
    +x: without those rows the shaft's axis went into the rim (its clearance above the cut
    -0.443 mm; `anatomy/clearance` -0.053 mm); with them, +0.069 mm and +0.066 mm. Both stay
    within the bound of the other pushes (module docstring)."""
    low = 0.129802 - RAISED_M
    changes = {
        "operator.script": [
            {"hold": 0.1},
            {"push": [1.0, 0.0, 0.0], "force": PUSH_N, "duration": RIM_S - 0.1},
        ],
        "sim.phantom.position": [0.005689, 0.001136, low],
        "sim.phantom.port": {"point": [0.0, 0.0, 0.143 - RAISED_M], "axis": [0, 0, 1], "radius": 0.009},
    }
    config = load_session(session_variant(tmp_path, "sinus_boundary_push", changes, "rim"))
    summary = run_session(config, tmp_path / "rim.rrd", duration=RIM_S)
    channels = read_trace(tmp_path / "rim.rrd")
    floor = _allowed_depth(config) - summary["registration_tre_max_m"]
    assert channels["anatomy/clearance"][1][:, 0].min() >= floor
    rim = _above_cut_clearance(config, channels)
    assert rim >= floor
    assert rim < 0.0005  # the push did reach the rim (within the margin of it)
