"""Trial metrics (teleop/study/metrics.py) on synthetic trial records whose values are worked out
by hand, and on one real short path-tracing run against its own summary."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from core.polyline import distance_to_polyline
from teleop.session import load_session, run_session
from teleop.study.metrics import METRICS, Metric, compute_metrics
from teleop.study.record import TrialRecord
from teleop.trace import TraceChannels, read_trace

ROOT = Path(__file__).resolve().parents[1]
DT = 0.001
PATH = ("hold", "trace_path", "hold")  # the path-tracing script's segments


def record(channels: dict, kinds=PATH, summary: dict | None = None) -> TrialRecord:
    """A trial of len(channel) ticks 0..N-1 with these channels ((N,) or (N, k) each)."""
    traced = TraceChannels()
    for entity, values in channels.items():
        values = np.asarray(values, dtype=float)
        values = values.reshape(len(values), -1)
        traced[entity] = (np.arange(len(values)), values)
    config = SimpleNamespace(script=SimpleNamespace(segment_kinds=tuple(kinds)))
    return TrialRecord(traced, summary or {}, (), config, DT)


# ticks 0-1 hold, 2-6 trace_path, 7-9 the last hold
SEGMENTS = [0, 0, 1, 1, 1, 1, 1, 2, 2, 2]
DISTANCE = [9.0, 9.0, 0.5e-3, 1.5e-3, 2.5e-3, 0.5e-3, math.nan, 9.0, 9.0, 9.0]


def test_path_error_is_over_the_traced_ticks_only() -> None:
    found = compute_metrics(
        ["path_error_mean_m", "path_error_sd_m", "path_error_max_m", "time_outside_tube_s"],
        record({"operator/segment": SEGMENTS, "task/path_distance": DISTANCE}),
    )
    # the finite traced samples: 0.5, 1.5, 2.5, 0.5 mm (the 9 m of the holds left out)
    assert found["path_error_mean_m"] == pytest.approx(1.25e-3)
    # deviations -0.75, 0.25, 1.25, -0.75 mm: squares 2.75 mm^2, over n - 1 = 3
    assert found["path_error_sd_m"] == pytest.approx(math.sqrt(2.75 / 3) * 1e-3)
    assert found["path_error_max_m"] == pytest.approx(2.5e-3)
    assert found["time_outside_tube_s"] == pytest.approx(2 * DT)  # 1.5 and 2.5 mm


def test_no_traced_segment_or_no_distance_is_nan() -> None:
    names = ["path_error_mean_m", "path_error_max_m", "time_outside_tube_s"]
    holds = record({"operator/segment": [0] * 10, "task/path_distance": DISTANCE}, kinds=("hold",))
    unmeasured = record({"operator/segment": SEGMENTS})
    for trial in (holds, unmeasured):
        assert all(math.isnan(value) for value in compute_metrics(names, trial).values())


def test_completion_runs_from_the_first_to_the_last_task_tick() -> None:
    kinds = ("hold", "move", "clutch", "move", "hold")
    # the task: segments 1-3 at ticks 2..6 (the clutch inside it counts); 3 hold ticks follow
    done = record({"operator/segment": [0, 0, 1, 1, 2, 3, 3, 4, 4, 4]}, kinds)
    assert compute_metrics(["completion_s"], done)["completion_s"] == pytest.approx(5 * DT)
    # the path-tracing script: its trace_path's 5 ticks
    assert METRICS["completion_s"].compute(record({"operator/segment": SEGMENTS})) == pytest.approx(5 * DT)
    # a script over (segment = the number of segments) right after its task
    over = record({"operator/segment": [0, 1, 1, 1, 2, 2]}, ("hold", "trace_path"))
    assert METRICS["completion_s"].compute(over) == pytest.approx(3 * DT)
    # the run ended inside the task: not completed
    cut = record({"operator/segment": [0, 0, 1, 1, 1]}, PATH)
    assert math.isnan(METRICS["completion_s"].compute(cut))


def test_force_peak_and_the_time_above_the_limit() -> None:
    force = np.zeros((10, 3))
    force[1] = (0.003, 0.004, 0.0)  # 5 mN
    force[3:6, 2] = (0.008, 0.009, 0.0071)  # above 7 mN for exactly 3 ticks
    force[7, 0] = 0.007  # at the limit, not above it
    limited = record({"tissue/force": force, "scaling/force_limit": [0.007] * 10})
    found = compute_metrics(["peak_tissue_force_n", "time_above_limit_s"], limited)
    assert found == pytest.approx({"peak_tissue_force_n": 0.009, "time_above_limit_s": 3 * DT})
    unlimited = record({"tissue/force": force, "scaling/force_limit": [math.nan] * 10})
    assert math.isnan(METRICS["time_above_limit_s"].compute(unlimited))
    assert METRICS["peak_tissue_force_n"].compute(unlimited) == pytest.approx(0.009)


def test_the_peel_rate_is_the_peeled_length_over_the_time_the_front_moved() -> None:
    # length (um): moves 1 um a tick on 3 ticks, and creeps 1e-7 um (below 1 nm a tick) once
    length = np.array([0, 0, 0, 1, 2, 3, 3, 3, 3 + 1e-7, 3 + 1e-7]) * 1e-6
    peel = np.zeros((10, 5))
    peel[:, 0] = length
    trial = record({"tissue/peel": peel}, summary={"peeled_length_m": 3e-6, "tears": 0})
    found = compute_metrics(["mean_peel_rate_m_s", "peeled_length_m", "tears"], trial)
    assert found["mean_peel_rate_m_s"] == pytest.approx((3e-6 + 1e-13) / (3 * DT))
    assert found["peeled_length_m"] == 3e-6 and found["tears"] == 0.0
    still = np.zeros((10, 5))
    assert math.isnan(METRICS["mean_peel_rate_m_s"].compute(record({"tissue/peel": still})))
    assert math.isnan(METRICS["mean_peel_rate_m_s"].compute(record({})))


def test_tremor_is_the_per_axis_rms_of_the_8_12_hz_band_over_the_traced_part() -> None:
    ticks, amplitude = 3000, 1e-4
    t = np.arange(ticks) * DT
    tip = np.zeros((ticks, 3))
    # 10 Hz of amplitude A on x and on y (a quarter period apart), a 1 Hz sway of 1 mm and a
    # 5 mm/s ramp on x that the band leaves out: |x_bp|^2 = A^2 (sin^2 + cos^2) = A^2 each tick,
    # over 3 axes: A / sqrt(3) per axis
    tip[:, 0] = amplitude * np.sin(2 * np.pi * 10 * t) + 1e-3 * np.sin(2 * np.pi * t) + 0.005 * t
    tip[:, 1] = amplitude * np.cos(2 * np.pi * 10 * t)
    segment = np.where(t < 1.0, 0, np.where(t < 2.0, 1, 2))
    trial = record({"tip/position": tip, "operator/segment": segment})
    # the filter's gain at 10 Hz, run forward and back, is 1 - 1e-8 (scipy.signal.sosfreqz)
    assert METRICS["tremor_rms_m"].compute(trial) == pytest.approx(amplitude / math.sqrt(3), rel=1e-3)
    one_axis = tip.copy()
    one_axis[:, 1] = 0.0  # one axis of 3: A^2 / 2 on it, A / sqrt(6) per axis
    found = METRICS["tremor_rms_m"].compute(record({"tip/position": one_axis, "operator/segment": segment}))
    assert found == pytest.approx(amplitude / math.sqrt(6), rel=1e-3)
    held = record({"tip/position": one_axis, "operator/segment": np.zeros(ticks)}, kinds=("hold",))
    assert METRICS["tremor_rms_m"].compute(held) == pytest.approx(amplitude / math.sqrt(6), rel=1e-2)


def _bounded(clearance: list[float], *margins: float | None) -> TrialRecord:
    """A trial with `controller/clearance` and phantom_boundary constraints of these margins
    (None: the constraint's default, 0.5 mm)."""
    trial = record({"controller/clearance": clearance})
    constraints = tuple(
        SimpleNamespace(kind="phantom_boundary", params={} if margin is None else {"margin": margin})
        for margin in margins
    )
    config = SimpleNamespace(script=trial.config.script, controller=SimpleNamespace(constraints=constraints))
    return TrialRecord(trial.channels, {}, (), config, DT)


def test_clearance_and_overshoot_past_the_boundary_margin() -> None:
    names = ["min_clearance_m", "overshoot_m"]
    clear = _bounded([math.nan, 0.002, 0.0007, 0.001], None)  # never inside the 0.5 mm margin
    assert compute_metrics(names, clear) == {"min_clearance_m": 0.0007, "overshoot_m": 0.0}
    inside = _bounded([0.002, 0.0002, 0.0004, 0.001], 0.0005)  # 0.3 mm inside the margin
    assert compute_metrics(names, inside) == pytest.approx({"min_clearance_m": 0.0002, "overshoot_m": 0.0003})
    two = _bounded([0.002, 0.0008], 0.001, 0.0005)  # the smaller margin counts: 0.8 mm is outside it
    assert compute_metrics(names, two)["overshoot_m"] == 0.0
    assert all(math.isnan(value) for value in compute_metrics(names, record({})).values())
    unbounded = _bounded([0.002, 0.0002])  # clearance but no boundary constraint: no margin
    assert math.isnan(compute_metrics(names, unbounded)["overshoot_m"])
    # the clearance is unsigned: a shaft on (or past) the wall reads 0, the intrusion the whole
    # margin and no more
    on_wall = _bounded([0.001, 0.0, 0.0001], 0.0005)
    assert compute_metrics(names, on_wall) == {"min_clearance_m": 0.0, "overshoot_m": 0.0005}
    assert "Capped at the margin" in METRICS["overshoot_m"].doc and "margin" in METRICS["overshoot_m"].label


def test_the_summary_counts_and_their_nulls() -> None:
    names = ["tears", "controller_failures", "safety_events", "peeled_length_m"]
    freehand = {"tears": None, "controller_failures": None, "safety_events": 3, "peeled_length_m": None}
    found = compute_metrics(names, record({}, summary=freehand))
    assert found["safety_events"] == 3.0
    assert math.isnan(found["tears"]) and math.isnan(found["controller_failures"])
    assert math.isnan(found["peeled_length_m"])


def test_the_registry_names_units_and_refusals() -> None:
    suffix_unit = {"_m_s": "m/s", "_m": "m", "_s": "s", "_n": "N"}
    for name, metric in METRICS.items():
        unit = next((u for suffix, u in suffix_unit.items() if name.endswith(suffix)), "1")
        assert metric.name == name and metric.unit == unit, name
    with pytest.raises(ValueError, match=r"unknown metric.*speed_m_s.*expected one of path_error_mean_m"):
        compute_metrics(["path_error_mean_m", "speed_m_s"], record({}))
    with pytest.raises(ValueError, match="unit 'mm'"):
        Metric("error_mm", "mm", "the error", lambda r: 0.0)


def test_a_real_short_path_tracing_run_agrees_with_its_summary(tmp_path: Path) -> None:
    """The skull session with a 1 mm path: its metrics are finite and agree with the summary."""
    document = yaml.safe_load((ROOT / "configs/sessions/skull_path_tracing.yaml").read_text())
    document["operator"]["script"] = [
        {"hold": 0.05},
        {"trace_path": "wire", "offset": 0.003, "length": 0.001, "speed": 0.005},
        {"hold": 0.1},
    ]
    file = tmp_path / "short.yaml"
    file.write_text(yaml.safe_dump(document))
    config = load_session(file)
    summary = run_session(config, tmp_path / "short.rrd", duration=0.6)
    trial = TrialRecord.read(tmp_path / "short.rrd", summary, config)
    found = compute_metrics(list(METRICS), trial)
    finite = ["path_error_mean_m", "path_error_sd_m", "path_error_max_m", "completion_s"]
    finite += ["time_outside_tube_s", "peak_tissue_force_n", "tremor_rms_m", "controller_failures"]
    assert all(math.isfinite(found[name]) for name in finite), found
    traced = np.count_nonzero(trial.channels["operator/segment"][1][:, 0] == 1.0)
    assert found["completion_s"] == pytest.approx(traced * DT) and 0.2 < found["completion_s"] < 0.5
    assert 0.0 <= found["path_error_mean_m"] <= found["path_error_max_m"]
    assert found["path_error_max_m"] <= np.nanmax(trial.channels["task/path_distance"][1])
    assert found["time_outside_tube_s"] <= found["completion_s"]
    assert found["peak_tissue_force_n"] <= summary["peak_tip_force_n"]
    assert found["controller_failures"] == summary["controller_failures"]
    assert found["safety_events"] == summary["safety_events"]
    assert math.isnan(found["tears"]) and math.isnan(found["min_clearance_m"])


def test_an_unguided_robot_run_is_measured_against_the_wire_its_script_traces(tmp_path: Path) -> None:
    """The steady hand without the wire constraint (path_tracing's `cooperative`): the trace's
    `task/path_distance` is the tip's distance to the true wire 3 mm outward, as the script
    traces it (not absent, which made every path metric NaN)."""
    document = yaml.safe_load((ROOT / "configs/sessions/skull_path_tracing.yaml").read_text())
    del document["controller"]["constraints"]
    file = tmp_path / "unguided.yaml"
    file.write_text(yaml.safe_dump(document))
    config = load_session(file)
    run_session(config, tmp_path / "unguided.rrd", duration=0.4)
    channels = read_trace(tmp_path / "unguided.rrd")
    geometry = config.sim.phantom_geometry()
    outward = geometry["wire"] - geometry["vertices"].mean(axis=0)
    wire = geometry["wire"] + 0.003 * outward / np.linalg.norm(outward, axis=1, keepdims=True)
    ticks, tip = channels["tip/position"]
    distance_ticks, distance = channels["task/path_distance"]
    assert np.array_equal(distance_ticks, ticks)
    np.testing.assert_allclose(distance[:, 0], distance_to_polyline(tip, wire), rtol=0, atol=1e-12)
    assert distance[:, 0].max() < 0.001  # the hand holds the tip near the wire it traces
