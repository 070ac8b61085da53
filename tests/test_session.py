"""End-to-end cooperative sessions: outcomes, not just that they run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scaling.force_filter import design_force_filter
from scaling.limiting import guard_for
from teleop.cli import main
from teleop.report import summarize, write_report
from teleop.session import SessionConfigError, load_session, run_session
from teleop.trace import TraceWriteError, read_events, read_session_name, read_trace

ROOT = Path(__file__).resolve().parents[1]
PEEL = ROOT / "configs" / "sessions" / "membrane_peel.yaml"
MARGIN = 0.05  # of the limit: as in the scaling closed-loop test (filter error ~4 sigma)


@pytest.fixture(scope="module")
def peel_runs(tmp_path_factory):
    config = load_session(PEEL)
    folder = tmp_path_factory.mktemp("peel")
    limited_record: dict = {}
    limited = run_session(config, folder / "limited.rrd", record=limited_record)
    unlimited = run_session(config, folder / "unlimited.rrd", limit=False)
    return config, limited, unlimited, limited_record


def test_limited_peel_stays_under_the_limit_and_peels(peel_runs) -> None:
    config, limited, _, _ = peel_runs
    f_max = config.scaling.limit.f_max
    assert limited["tears"] == 0
    assert limited["peeled_length_m"] > 0.005  # it peeled (more than 5 mm of front)
    assert limited["peak_tip_force_n"] <= f_max * (1 + MARGIN)
    # And it worked at the limit the estimate leaves: the guard holds it f_max - g lower, where
    # 4 estimate SDs exceed the 10 % margin (2 mN along the shaft: g = 2.53 mN, docs/sensing.md).
    guard = guard_for(f_max, design_force_filter(config.scaling.filter).estimate_sigma)
    assert guard > 0.0
    assert limited["peak_tip_force_n"] > 0.9 * (f_max - guard)
    assert limited["controller_failures"] == 0


def test_same_script_without_limiting_tears(peel_runs) -> None:
    config, _, unlimited, _ = peel_runs
    assert unlimited["tears"] == 1
    assert unlimited["peak_tip_force_n"] > config.scaling.limit.f_max * (1 + MARGIN)


def test_trace_reads_back_as_recorded(peel_runs) -> None:
    _, limited, _, record = peel_runs
    channels = read_trace(limited["trace"])
    assert set(record) == set(channels)
    for entity, buffer in record.items():
        ticks, values = channels[entity]
        np.testing.assert_array_equal(ticks, np.arange(len(buffer)))
        np.testing.assert_array_equal(values, buffer)  # bit for bit
    assert {"tissue/force", "tip/force_sensed"} <= set(channels)
    assert read_session_name(limited["trace"]) == "membrane_peel"  # the report's titles use it


def test_a_session_that_raises_leaves_a_readable_trace(tmp_path: Path) -> None:
    config = load_session(PEEL)

    def interrupt(tick: int, ticks: int) -> None:
        if tick >= 1000:
            raise KeyboardInterrupt

    trace = tmp_path / "interrupted.rrd"
    with pytest.raises(KeyboardInterrupt):
        run_session(config, trace, duration=3.0, progress=interrupt)
    summary = summarize(trace)
    assert summary["ticks"] == 1000
    files = write_report(trace, tmp_path / "interrupted")
    assert [file.name for file in files] == ["interrupted_tissue_force.png", "interrupted_peel.png"]
    assert main(["report", str(trace)]) == 0


def test_a_failure_setting_up_the_trace_scene_is_a_set_up_failure_with_its_event(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    class Broken:
        def __init__(self, *args: object) -> None:
            raise ValueError("no geometry")

    monkeypatch.setattr("teleop.session.build.SessionScene", Broken)
    trace = tmp_path / "scene.rrd"
    with pytest.raises(ValueError, match="no geometry"):
        run_session(load_session(PEEL), trace, duration=0.1)
    assert read_events(trace) == [(0, "set-up failed: ValueError: no geometry")]


def test_failures_in_the_set_up_and_in_the_loop_are_reported_with_their_trace(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    class Broken:
        def __init__(self, *args: object, **kwargs: object) -> None:  # ScriptedOperator's signature
            raise RuntimeError("no hand")

    with monkeypatch.context() as patch:
        patch.setattr("teleop.session.build.ScriptedOperator", Broken)
        trace = tmp_path / "setup.rrd"
        with pytest.raises(RuntimeError, match="no hand"):
            run_session(load_session(PEEL), trace, duration=0.1)
        # The set-up failure is in the trace, which has no ticks; report reads it.
        assert read_events(trace) == [(0, "set-up failed: RuntimeError: no hand")]
        assert summarize(trace)["ticks"] == 0
        assert main(["run", str(PEEL), "--trace", str(trace), "--duration", "0.1"]) == 1
        assert f"no hand); the trace up to the failure is in {trace}" in capsys.readouterr().err

    def fail_at_tick_500(tick: int, ticks: int) -> None:  # progress is called every 500 ticks
        if tick >= 500:
            raise ZeroDivisionError("in the loop")

    trace = tmp_path / "loop.rrd"
    with pytest.raises(ZeroDivisionError):
        run_session(load_session(PEEL), trace, duration=1.0, progress=fail_at_tick_500)
    assert summarize(trace)["ticks"] == 500
    with monkeypatch.context() as patch:
        patch.setattr("teleop.cli._progress", fail_at_tick_500)
        assert main(["run", str(PEEL), "--trace", str(trace), "--duration", "1.0"]) == 1
    assert "(ZeroDivisionError: in the loop); the trace up to the failure is in" in capsys.readouterr().err
    assert main(["report", str(trace)]) == 0


def test_cli_gui_without_a_display_is_a_clear_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert main(["run", str(PEEL), "--gui", "--trace", str(tmp_path / "gui.rrd")]) == 2
    assert "--gui: no display" in capsys.readouterr().err
    assert not (tmp_path / "gui.rrd").exists()  # nothing was started


def test_cli_run_json_and_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    trace = tmp_path / "short.rrd"
    assert main(["run", str(PEEL), "--duration", "0.2", "--trace", str(trace), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    keys = {
        "session",
        "simulated_s",
        "wall_s",
        "realtime_factor",
        "peak_tip_force_n",
        "tip_force_limit_n",
        "tears",
        "controller_failures",
        "safety_events",
        "trace",
    }
    assert keys <= set(summary) and summary["simulated_s"] == pytest.approx(0.2)
    broken = tmp_path / "broken.yaml"
    broken.write_text(PEEL.read_text().replace("f_max: 0.007", "f_max: -0.007"))
    assert main(["run", str(broken)]) == 1
    assert "scaling.limit.f_max" in capsys.readouterr().err
    assert main(["check", str(broken)]) == 1
    assert main(["report", str(tmp_path / "missing.rrd")]) == 1
    capsys.readouterr()
    # A file rerun cannot decode: a clear error, not a traceback. A trace cut short: the report
    # of its complete chunks, said to be cut (tests/test_trace_streaming.py checks the values).
    (tmp_path / "junk.rrd").write_text("not a recording")
    assert main(["report", str(tmp_path / "junk.rrd")]) == 1
    assert f"{tmp_path / 'junk.rrd'}: not a readable vfteleop trace" in capsys.readouterr().err
    (tmp_path / "cut.rrd").write_bytes(trace.read_bytes()[: trace.stat().st_size // 2])
    assert main(["report", str(tmp_path / "cut.rrd"), "--json"]) == 0
    captured = capsys.readouterr()
    assert f"WARNING {tmp_path / 'cut.rrd'}: the trace was cut short" in captured.err
    assert json.loads(captured.out.strip().splitlines()[-1])["cut"] is True
    assert main(["list"]) == 0
    # A trace path that cannot be written fails before the session runs; a bad seed is usage.
    assert main(["run", str(PEEL), "--trace", str(tmp_path), "--duration", "0.1"]) == 1
    assert f"{tmp_path}: cannot write the trace" in capsys.readouterr().err
    assert main(["run", str(PEEL), "--seed", "-1", "--trace", str(trace)]) == 2
    assert "--seed" in capsys.readouterr().err


def test_run_session_rejects_bad_arguments_before_running(tmp_path: Path) -> None:
    config = load_session(PEEL)
    with pytest.raises(TraceWriteError, match="cannot write the trace"):
        run_session(config, tmp_path, duration=0.1)  # a folder
    with pytest.raises(ValueError, match="seed"):
        run_session(config, tmp_path / "t.rrd", seed=-1)
    with pytest.raises(ValueError, match="duration"):
        run_session(config, tmp_path / "t.rrd", duration=-1.0)


SURFACE = ROOT / "configs" / "sessions" / "surface_following.yaml"


@pytest.fixture(scope="module")
def surface_run(tmp_path_factory):
    import dataclasses

    config = load_session(SURFACE)
    # Stall the fixture's updater for 0.5 s once the hand rests on the surface.
    stalled = dataclasses.replace(config, teleop=dataclasses.replace(config.teleop, updater_stall=(8.5, 9.0)))
    record: dict = {}
    summary = run_session(stalled, tmp_path_factory.mktemp("surface") / "surface.rrd", record=record)
    return stalled, summary, record


def test_surface_fixture_keeps_the_tip_in_its_band(surface_run) -> None:
    _, summary, record = surface_run
    depth = record["tissue/contact"][:, 0]
    engaged_on_surface = slice(2000, 8000)  # after the approach, before the stall
    assert np.all(depth[engaged_on_surface] > 0.0)  # in contact throughout
    assert np.all(depth[engaged_on_surface] < 0.0005)  # and never deeper than 0.5 mm
    travel = np.ptp(record["tip/position"][engaged_on_surface, :2], axis=0)
    assert travel.max() > 0.002  # while the tool travelled millimetres along the slab
    assert summary["controller_failures"] == 0


def test_clutch_causes_no_jump_in_the_slave_command(surface_run) -> None:
    _, _, record = surface_run
    engaged = record["mapping/engaged"][:, 0]
    desired = record["slave/desired_position"]
    twist = np.linalg.norm(record["tool/twist_command"][:, :3], axis=1)
    tip_steps = np.linalg.norm(np.diff(record["tip/position"], axis=0), axis=1)
    switches = np.flatnonzero(np.diff(engaged) != 0)
    assert len(switches) >= 2  # clutch pressed and released
    # The command is a velocity: at every switch it is no larger than when following, and the
    # tip moves no more than it does while following (engage re-anchors at the tip: no jump).
    following = engaged[1:] > 0
    assert twist[switches + 1].max() <= np.percentile(twist[1:][following], 99) + 1e-12
    for switch in switches:
        assert (
            tip_steps[max(switch - 2, 0) : switch + 3].max() <= np.percentile(tip_steps[following], 99) + 1e-9
        )
    clutched = np.flatnonzero(engaged == 0)
    assert np.ptp(desired[clutched[1:]], axis=0).max() == 0.0  # the slave holds while clutched
    assert twist[clutched[1:]].max() == 0.0  # and is commanded no motion


def test_a_stalled_fixture_updater_lets_the_fixture_expire(surface_run) -> None:
    config, _, record = surface_run
    remaining = record["fixtures/remaining_cycles"][:, 0]
    fixture_force = np.linalg.norm(record["master/fixture_wrench"][:, :3], axis=1)
    start = 8500
    timeout = config.teleop.fixtures["slab"].configured_cycles
    assert timeout == 40  # 0.04 s at the 1 kHz master loop
    assert remaining[start - 1] == timeout - 1  # armed every tick while the updater runs
    assert remaining[start + timeout - 2] == 0 or remaining[start + timeout - 1] == 0
    assert np.all(fixture_force[start + timeout + 1 : 9000] == 0.0)  # expired: renders nothing
    assert np.all(fixture_force[start : start + timeout - 2] > 0.0)  # acted until then
    assert remaining[9100] == timeout - 1  # re-armed when the updater resumed


def test_skull_path_tracing_follows_the_wire(tmp_path: Path) -> None:
    config = load_session(ROOT / "configs" / "sessions" / "skull_path_tracing.yaml")
    record: dict = {}
    summary = run_session(config, tmp_path / "skull.rrd", record=record)
    assert summary["controller_failures"] == 0
    geometry = config.sim.phantom_geometry()
    centre = geometry["vertices"].mean(axis=0)
    wire = geometry["wire"]
    curve = wire + 0.003 * (wire - centre) / np.linalg.norm(wire - centre, axis=1, keepdims=True)
    tips = record["tip/position"][300:]
    # Distance from each tip sample to the polyline.
    starts, segments = curve[:-1], np.diff(curve, axis=0)
    t = np.clip(
        np.einsum("nij,ij->ni", tips[:, None, :] - starts, segments)
        / np.einsum("ij,ij->i", segments, segments),
        0,
        1,
    )
    nearest = starts + t[..., None] * segments
    error = np.min(np.linalg.norm(tips[:, None, :] - nearest, axis=2), axis=1)
    assert error.max() < np.sqrt(2) * 5e-5 + 1e-6  # the band is +-tolerance on each lateral axis
    # The trace's path error (the writer process derives it) is this distance, in m and in mm.
    channels = read_trace(summary["trace"])
    ticks, distance = channels["task/path_distance"]
    np.testing.assert_array_equal(ticks, np.arange(len(record["tip/position"])))
    np.testing.assert_allclose(distance[300:, 0], error, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(channels["plots/path/distance_mm"][1], distance * 1e3)
    assert np.ptp(tips[:, 0]) > 0.01  # more than a centimetre along the wire
    assert np.ptp(tips[:, 2]) > 0.0005  # and the tool followed it down the crown


def test_sinus_walls_hold_the_shaft_off(tmp_path: Path) -> None:
    from core.mesh import MeshQuery, TriangleMesh

    config = load_session(ROOT / "configs" / "sessions" / "sinus_forbidden_region.yaml")
    assert config.sim.phantom.collide and config.sim.phantom.port is not None  # the walls push back
    record: dict = {}
    summary = run_session(config, tmp_path / "sinus.rrd", record=record)
    # One fault, and only at the start: the tip-force filter starts from its first reading, 2 mN
    # of axial noise (docs/sensing.md) that uForce (gamma 500) turns into 5 mm/s along the
    # shaft on the first tick, past the robot's bound, which scales it down (an event).
    faults = {name: count for name, count in summary["faults"].items() if count}
    assert faults == {"speed_saturation": 1} and summary["safety_events"] == 1
    events = read_events(tmp_path / "sinus.rrd")
    assert [tick for tick, text in events if text.startswith("speed_saturation:")] == [0]
    assert summary["controller_failures"] == 0
    # The controller kept the shaft off the walls: the physics' walls never had to push
    # (tests/test_phantom_collision.py: they do when the tool is driven into them).
    assert np.all(record["phantom/contact"] == 0.0)
    assert summary["phantom_peak_tip_force_n"] == 0.0 and summary["phantom_peak_tool_force_n"] == 0.0
    assert summary["phantom_contacts"] == 0  # no contact event either
    geometry = config.sim.phantom_geometry()
    surface = MeshQuery(TriangleMesh(geometry["vertices"], geometry["triangles"]))
    signed = [surface.signed_distance(tip) for tip in record["tip/position"][::10]]
    assert min(signed) > 0.0005 - 3e-5  # the 0.5 mm margin, up to linearization on the facets
    assert min(signed) < 0.0006  # the operator did push the tool against the wall
    # The recorded clearance of the shaft (every point the boundary queries) holds the margin
    # too, and came as close: the shaft, not only the tip, is kept off the walls.
    clearance = record["controller/clearance"][:, 0]
    assert np.isfinite(clearance[1:]).all()
    assert 0.0005 - 3e-5 < clearance.min() < 0.0006


def test_teleop_trace_reads_back_as_recorded(surface_run) -> None:
    _, summary, record = surface_run
    channels = read_trace(summary["trace"])
    assert set(record) == set(channels)
    for entity, buffer in record.items():
        np.testing.assert_array_equal(channels[entity][1], buffer)
    assert {"master/command_before_safety", "master/command_after_safety", "fixtures/enabled"} <= set(
        channels
    )


def test_controller_rate_is_configurable(tmp_path: Path) -> None:
    text = PEEL.read_text().replace("  seed: 1\n", "  seed: 1\n  controller_rate_hz: 500.0\n")
    half_rate = tmp_path / "peel_500.yaml"
    half_rate.write_text(text)
    config = load_session(half_rate)
    assert config.control_every == 2
    summary = run_session(config, tmp_path / "peel_500.rrd")  # the whole peel, to the patch
    assert summary["tears"] == 0 and summary["peeled_length_m"] > 0.005
    assert summary["peak_tip_force_n"] <= config.scaling.limit.f_max * (1 + MARGIN)
    bad = tmp_path / "peel_333.yaml"
    bad.write_text(PEEL.read_text().replace("  seed: 1\n", "  seed: 1\n  controller_rate_hz: 333.0\n"))
    assert main(["check", str(bad)]) == 1


def test_physics_and_master_loop_rates_are_configurable(tmp_path: Path) -> None:
    rates = "  seed: 1\n  physics_rate_hz: 2000.0\n  master_loop_rate_hz: 500.0\n"
    path = tmp_path / "peel_rates.yaml"
    path.write_text(PEEL.read_text().replace("  seed: 1\n", rates))
    config = load_session(path)
    assert (config.physics_substeps, config.master_every, config.control_every) == (2, 2, 1)
    assert config.sim.world.timestep == pytest.approx(0.0005)
    assert config.scaling.filter.rate_hz == pytest.approx(1000.0)  # the filter takes every reading
    summary = run_session(config, tmp_path / "peel_rates.rrd")  # the whole peel, to the patch
    ticks = round(config.duration / 0.001)
    assert summary["simulated_s"] == pytest.approx(config.duration)  # a tick is 1 ms whatever the rates
    assert summary["physics_steps"] == 2 * ticks
    assert (summary["master_loop_cycles"], summary["controller_cycles"]) == (ticks // 2, ticks)
    # The same protocol peels within the limit: faster physics, a slower force loop, and the
    # servo setpoints interpolated between controller cycles (without that, 8.9 mN here).
    assert summary["tears"] == 0 and summary["peeled_length_m"] > 0.005
    assert summary["peak_tip_force_n"] <= config.scaling.limit.f_max * (1 + MARGIN)
    bad_values = (
        ("physics_rate_hz", 1500.0),
        ("master_loop_rate_hz", 300.0),
        ("physics_rate_hz", 0),
        ("physics_rate_hz", ".inf"),  # was an OverflowError from round()
        ("controller_rate_hz", ".nan"),
        ("duration", ".inf"),  # was accepted
        ("duration", ".nan"),  # was accepted
    )
    for key, value in bad_values:
        bad = tmp_path / f"bad_{key}.yaml"
        text = PEEL.read_text().replace("  duration: 24.0\n", "")
        bad.write_text(text.replace("  seed: 1\n", f"  seed: 1\n  {key}: {value}\n"))
        with pytest.raises(SessionConfigError, match=key):
            load_session(bad)


def test_teleop_check_accepts_every_shipped_config(capsys: pytest.CaptureFixture[str]) -> None:
    shipped = sorted((ROOT / "configs").glob("*/*.yaml"))
    assert len(shipped) >= 10
    assert main(["check", *map(str, shipped)]) == 0
    assert capsys.readouterr().out.count("OK ") == len(shipped)


def test_a_pipeline_that_fails_to_start_still_closes_the_trace_and_the_physics(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import pybullet

    from teleop.session import runner

    built, build = [], runner.build_session

    def keep(*args, **kwargs):
        built.append(build(*args, **kwargs))
        return built[-1]

    class Broken:
        def __init__(self, session) -> None:
            raise RuntimeError("broken pipeline")

    monkeypatch.setattr(runner, "build_session", keep)
    monkeypatch.setitem(runner.PIPELINES, "cooperative", Broken)
    trace = tmp_path / "broken.rrd"
    with pytest.raises(RuntimeError, match="broken pipeline"):
        run_session(load_session(PEEL), trace, duration=0.1)
    assert read_trace(trace) is not None and trace.stat().st_size > 0  # closed: a readable file
    client = built[0].world.client_id
    assert not pybullet.getConnectionInfo(physicsClientId=client)["isConnected"]


def test_a_session_without_a_membrane_reports_no_tears_rather_than_zero(tmp_path: Path) -> None:
    summary = run_session(
        load_session(ROOT / "configs" / "sessions" / "skull_path_tracing.yaml"),
        tmp_path / "s.rrd",
        duration=0.05,
    )
    assert summary["tears"] is None and summary["peeled_length_m"] is None
