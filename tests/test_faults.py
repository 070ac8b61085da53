"""Every fault kind, injected into a short session: its events at onset and recovery, its count in
the summary, the reaction docs/safety.md documents, and the exit code of `teleop run`."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import session_variant
from scipy.spatial.transform import Rotation

from teleop.cli import EXIT_OK, EXIT_SAFETY, main
from teleop.session import load_session, run_session
from teleop.trace import read_events

BRAKE = 0.9 * 4.0  # N s/m: the Touch's brake damping (brake_damping_share x max damping)


def run(path: Path, tmp_path: Path, duration: float) -> tuple[dict, dict, list[tuple[int, str]]]:
    record: dict = {}
    summary = run_session(load_session(path), tmp_path / "run.rrd", duration=duration, record=record)
    return summary, record, read_events(summary["trace"])


def episode(events: list[tuple[int, str]], kind: str) -> tuple[int, int | None]:
    """(onset tick, recovery tick or None) of the first episode of `kind`."""
    onsets = [tick for tick, text in events if text.startswith(f"{kind}") and "cleared" not in text]
    recoveries = [tick for tick, text in events if text.startswith(f"{kind} cleared")]
    assert onsets, f"no {kind} event in {events}"
    return onsets[0], (recoveries[0] if recoveries else None)


def exit_code(path: Path, tmp_path: Path, duration: float) -> int:
    return main(
        ["run", str(path), "--trace", str(tmp_path / "cli.rrd"), "--duration", str(duration), "--json"]
    )


def test_a_dead_tip_sensor_holds_the_slave_and_brakes_the_master(tmp_path: Path) -> None:
    fault = [{"kind": "tip_sensor_dead", "start": 1.0, "end": 1.3}]
    path = session_variant(tmp_path, "surface_following", {"faults": fault})
    summary, record, events = run(path, tmp_path, 1.6)
    onset, recovery = episode(events, "tip_sensor_dead")
    assert 1000 < onset <= 1010  # after max_misses = 10 missing readings
    assert recovery == 1300  # the first reading back
    assert summary["faults"]["tip_sensor_dead"] == 1
    assert summary["safety_violations"] == ["tip_sensor_dead (1 episode)"]
    held = slice(onset + 1, recovery)
    assert np.all(record["tool/twist_command"][held] == 0.0)  # the slave holds
    # The master brakes: damping only, -b v, whatever the command before safety was.
    velocity = np.diff(record["master/position"], axis=0)[held.start - 1 : held.stop - 1] / 0.001
    np.testing.assert_allclose(record["master/command_after_safety"][held, :3], -BRAKE * velocity, atol=1e-9)
    assert any("re-anchored after a fault hold" in text for _, text in events)
    assert exit_code(path, tmp_path, 1.6) == EXIT_SAFETY


def test_a_dead_tip_sensor_holds_the_tool_in_cooperative_mode(tmp_path: Path) -> None:
    fault = [{"kind": "tip_sensor_dead", "start": 2.0, "end": 2.4}]
    path = session_variant(tmp_path, "membrane_peel", {"faults": fault})
    summary, record, events = run(path, tmp_path, 3.0)
    onset, recovery = episode(events, "tip_sensor_dead")
    assert 2000 < onset <= 2010 and recovery == 2400
    twist = record["tool/twist_command"]
    assert np.all(twist[onset + 1 : recovery] == 0.0) and np.any(twist[recovery + 1 :] != 0.0)
    assert summary["faults"]["tip_sensor_dead"] == 1 and summary["safety_violations"]
    assert exit_code(path, tmp_path, 3.0) == EXIT_SAFETY


def test_a_dead_handle_sensor_holds_the_tool(tmp_path: Path) -> None:
    fault = [{"kind": "handle_sensor_dead", "start": 1.0, "end": 1.5}]
    path = session_variant(tmp_path, "membrane_peel", {"faults": fault})
    summary, record, events = run(path, tmp_path, 2.0)
    onset, recovery = episode(events, "handle_sensor_dead")
    assert 1000 < onset <= 1010 and recovery == 1500
    assert np.all(record["tool/twist_command"][onset + 1 : recovery] == 0.0)
    assert summary["faults"]["handle_sensor_dead"] == 1
    assert summary["safety_violations"] == ["handle_sensor_dead (1 episode)"]


def test_a_stalled_slave_makes_the_master_command_stale_for_the_watchdog(tmp_path: Path) -> None:
    fault = [{"kind": "slave_stall", "start": 1.0, "end": 1.2}]
    path = session_variant(tmp_path, "surface_following", {"faults": fault})
    summary, record, events = run(path, tmp_path, 1.5)
    onset, recovery = episode(events, "watchdog")
    assert onset == 1000 + 10  # stale for more than watchdog_cycles = 10 master cycles
    assert recovery == 1200  # the first sample after the stall is fresh
    assert np.all(record["master/command_after_safety"][onset:recovery] == 0.0)  # no force rendered
    assert np.any(record["master/command_after_safety"][recovery + 5 :] != 0.0)
    q_still = np.ptp(record["tip/position"][1005:1200], axis=0).max()
    assert q_still < 1e-6  # the servos hold the last setpoint while the slave's controller stalls
    assert summary["faults"]["watchdog"] == 1
    assert summary["faults"]["tip_sensor_dead"] == 0  # no sample is not a missing sample
    assert summary["safety_violations"] == []
    assert exit_code(path, tmp_path, 1.5) == EXIT_OK


def test_an_expired_fixture_raises_an_event_and_its_rearming_another(tmp_path: Path) -> None:
    path = session_variant(tmp_path, "surface_following", {"fixtures.updater_stall": [1.0, 1.2]})
    summary, _, events = run(path, tmp_path, 1.5)
    onset, recovery = episode(events, "fixture_expired:slab")
    assert onset == 999 + 40  # armed for 40 cycles (0.04 s) at the last update (tick 999), silent after
    assert recovery == 1200  # re-armed when the updater reports in again
    assert summary["faults"]["fixture_expired:slab"] == 1


def test_a_start_up_gate_that_never_opens_is_a_fault(tmp_path: Path) -> None:
    # A 10 mN quiet threshold against the surface fixture's 0.2 N bias: never quiet.
    path = session_variant(tmp_path, "surface_following", {"master.safety": {"startup_force": 0.01}})
    summary, record, events = run(path, tmp_path, 1.5)
    onset, recovery = episode(events, "startup_gate")
    assert onset == 1001 and recovery is None  # more than startup_timeout = 1 s after the first cycle
    assert np.all(record["master/command_after_safety"] == 0.0)
    assert summary["faults"]["startup_gate"] == 1


def test_a_tracking_error_past_its_bound_holds_until_the_next_clutch(tmp_path: Path) -> None:
    # A 2 mN limit holds the slave at the slab while the hand presses the master on: the error
    # grows to about 0.1 mm, past a 50 um bound.
    changes = {"mapping.tracking_error_limit": 5.0e-5, "scaling.limit": {"f_max": 0.002, "f_spring": 0.0004}}
    path = session_variant(tmp_path, "surface_following", changes)
    summary, record, events = run(path, tmp_path, 4.2)
    onset, recovery = episode(events, "tracking_hold")
    clutch = next(tick for tick, text in events if text.startswith("clutch pressed"))
    assert onset < clutch and recovery == clutch  # the hold ends with the clutch (dVRK)
    held = record["tool/twist_command"][onset + 1 : clutch]
    # No intent while held: the slave moves only if the limiter backs it off the slab (the
    # tissue is pushed down, -z, so backing off is +z), never into it nor sideways.
    assert np.all(held[:, [0, 1, 3, 4, 5]] == 0.0) and np.all(held[:, 2] >= 0.0)
    assert np.all(record["mapping/state"][onset + 1 : clutch] == 2.0)  # HELD
    assert record["mapping/tracking_error"][onset, 0] > 5.0e-5
    assert summary["faults"]["tracking_hold"] >= 1 and summary["max_tracking_error_m"] > 5.0e-5
    assert exit_code(path, tmp_path, 4.2) == EXIT_SAFETY


def test_speed_saturation_bounds_the_tip_speed(tmp_path: Path) -> None:
    # The operator leans on the handle with 3 N: alpha F_h = 6 mm/s against a 4 mm/s bound.
    # An isotropic 0.25 mN sensor: with the FBG tool's 2 mN along the shaft the guard holds the
    # 7 mN limit at 4.5 mN (docs/sensing.md), and the flap's pull reaches it within the window.
    changes = {
        "sim.robot.max_tip_speed": 0.004,
        "sim.tip_sensor": {"noise": 0.00025},
        "scaling.limit.spring_speed": None,  # the session's (the largest stable), not the peel's 5 mm/s
        "operator.script": [{"hold": 0.2}, {"push": [3.0, 0.0, 0.0], "duration": 0.6}, {"hold": 0.5}],
    }
    path = session_variant(tmp_path, "membrane_peel", changes)
    summary, record, events = run(path, tmp_path, 1.2)
    onset, recovery = episode(events, "speed_saturation")
    assert onset >= 200 and recovery is not None  # from the push on (tick 200)
    commanded = np.linalg.norm(record["tool/twist_command"][:, :3], axis=1)
    assert commanded.max() <= 0.004 * (1 + 1e-12)
    # At the bound: the limiter then scales the lateral (y, z) components of uForce's response to
    # the flap's pull, which takes up to 0.4 % off the norm on a few ticks (0.2 % in the
    # isotropic world-frame sensor's realization): 99 % of the window within 0.2 %, all within 1 %.
    window = commanded[onset + 20 : onset + 500]
    assert np.quantile(window, 0.01) == pytest.approx(0.004, rel=2e-3)
    assert window.min() >= 0.99 * 0.004
    assert np.diff(commanded).max() <= 0.1 * 0.004 * (1 + 1e-9)  # ramped: a tenth of it per cycle
    measured = np.linalg.norm(np.diff(record["tip/position"], axis=0), axis=1) / 0.001
    assert measured.max() <= 0.004 * 1.05  # the tool follows at most at the bound (servo overshoot)
    assert summary["faults"]["speed_saturation"] >= 1


def test_an_infeasible_controller_is_relaxed_with_an_event(tmp_path: Path) -> None:
    # A hard floor 20 mm above the tip: no joint step within the limits reaches it in a cycle.
    floor = {"kind": "boundary_planes", "name": "floor", "points": [[0, 0, 0.16]], "normals": [[0, 0, 1]]}
    path = session_variant(tmp_path, "skull_path_tracing", {"controller.constraints": [floor]})
    summary, record, events = run(path, tmp_path, 0.3)
    onset, _ = episode(events, "controller_relaxed")
    assert onset == 0
    assert summary["faults"]["controller_relaxed"] == 1  # one episode, not an event per cycle
    relaxed = np.count_nonzero(record["controller/status"][:, 0] == 1.0)
    assert relaxed > 1 and sum("controller_relaxed" in text for _, text in events) <= 2  # onset (+ recovery)
    # The relaxed rows push the tool up toward the floor as fast as the QP allows: the robot's
    # speed bound still holds, the joint step scaled down to it.
    assert summary["faults"]["step_speed_saturation"] >= 1
    speed = np.linalg.norm(np.diff(record["tip/position"], axis=0), axis=1) / 0.001
    assert speed.max() <= 0.05 * 1.05 and speed.max() > 0.045


def test_a_non_finite_intent_is_held_and_a_non_finite_feedback_renders_nothing(tmp_path: Path) -> None:
    faults = [
        {"kind": "non_finite_intent", "start": 1.0, "end": 1.005},
        {"kind": "non_finite_feedback", "start": 1.2, "end": 1.205},
    ]
    path = session_variant(tmp_path, "surface_following", {"faults": faults})
    summary, record, events = run(path, tmp_path, 1.4)
    onset, recovery = episode(events, "non_finite_slave_command")
    assert (onset, recovery) == (1000, 1005)
    assert np.all(record["tool/twist_command"][1000:1005] == 0.0)  # a hold, never the NaN
    onset, recovery = episode(events, "non_finite_master_command")
    assert (onset, recovery) == (1200, 1205)
    assert np.all(np.isfinite(record["master/command_after_safety"]))
    assert (
        summary["faults"]["non_finite_slave_command"] == 1
        and summary["faults"]["non_finite_master_command"] == 1
    )
    cooperative = session_variant(tmp_path, "membrane_peel", {"faults": faults[:1]}, "cooperative")
    summary, record, events = run(cooperative, tmp_path, 1.1)
    assert episode(events, "non_finite_slave_command") == (1000, 1005)
    assert np.all(record["tool/twist_command"][1000:1005] == 0.0)


def test_a_saturated_tip_sensor_reads_full_scale(tmp_path: Path) -> None:
    # 50 mN spikes on a 25 mN sensor: clipped at full scale on the tool axis they hit, and
    # flagged; the filter rejects them.
    sensor = {"noise": 0.00025, "range": 0.025, "spike_probability": 0.01, "spike_magnitude": 0.05}
    path = session_variant(tmp_path, "surface_following", {"sim.tip_sensor": sensor})
    summary, record, events = run(path, tmp_path, 1.0)
    onset, _ = episode(events, "tip_sensor_saturated")
    # In the tool frame (the tick's rotation, read before its physics step: the arm turns by
    # far less than 1e-4 rad in a tick), the largest axis reads the full scale, never beyond.
    valid = ~np.isnan(record["tip/force_sensed"][:, 0])
    world_R_tool = Rotation.from_quat(record["tip/rotation_xyzw"][valid]).as_matrix()
    in_tool = np.einsum("kji,kj->ki", world_R_tool, record["tip/force_sensed"][valid])
    assert np.abs(in_tool).max() == pytest.approx(0.025, rel=1e-4)
    flagged = record["tip/sensor_saturated"][:, 0]
    assert set(np.unique(flagged)) == {0.0, 1.0}  # a flag: 1 on the ticks that clipped, else 0
    assert not flagged[:onset].any()  # nothing clipped before the fault's onset
    np.testing.assert_array_equal(flagged[valid] == 1.0, np.abs(in_tool).max(axis=1) > 0.025 * (1 - 1e-4))
    assert summary["faults"]["tip_sensor_saturated"] >= 1
    assert summary["tip_sensor_saturated_readings"] == int(flagged.sum())  # a physics step a tick
    assert np.abs(record["tip/force_filtered"]).max() < 0.002  # the filter's gate held


def test_after_a_dead_sensor_the_limit_sees_no_phantom_force(tmp_path: Path) -> None:
    # A 500 ms outage while the master moves on: the estimate restarts from the first reading
    # back (extrapolating its rate over the outage once made the limiter back off at 35 mm/s
    # into the slab, from a 20 mN force that was not there).
    fault = [{"kind": "tip_sensor_dead", "start": 2.0, "end": 2.5}]
    path = session_variant(tmp_path, "surface_following", {"session.seed": 3, "faults": fault})
    _, record, _ = run(path, tmp_path, 2.6)
    after = slice(2500, 2520)
    sensed, true = record["tip/force_filtered"][after], -record["tissue/force"][after]
    assert np.abs(sensed - (-true)).max() < 0.001  # the estimate is the force, within 1 mN
    assert record["tool/twist_command"][after, 2].min() >= 0.0  # never into the slab (-z)


def test_a_stalled_cooperative_slave_is_reported(tmp_path: Path) -> None:
    fault = [{"kind": "slave_stall", "start": 1.0, "end": 1.5}]
    path = session_variant(tmp_path, "membrane_peel", {"faults": fault})
    summary, _, events = run(path, tmp_path, 2.0)
    onset, recovery = episode(events, "slave_watchdog")
    # The last cycle ran at tick 999; the next was due at 1000; stale more than 10 ticks past it.
    assert onset == 1011 and recovery == 1500
    assert summary["faults"]["slave_watchdog"] == 1


def test_a_saturation_between_master_cycles_is_not_missed(tmp_path: Path) -> None:
    # A 100 Hz master loop reads the sensor's status every 10 readings: the status is latched.
    sensor = {"noise": 0.00025, "range": 0.025, "spike_probability": 0.01, "spike_magnitude": 0.05}
    changes = {"sim.tip_sensor": sensor, "session.master_loop_rate_hz": 100}
    path = session_variant(tmp_path, "surface_following", changes)
    summary, record, _ = run(path, tmp_path, 1.0)
    clipped = np.flatnonzero(record["tip/sensor_saturated"][:1000, 0] == 1.0)
    # The master cycle at tick 10 n sees the readings of ticks 10 n - 9 to 10 n; cycles in a row
    # that saw one make one episode.
    cycles = sorted({-(-int(t) // 10) for t in clipped})
    runs = 1 + sum(b - a > 1 for a, b in itertools.pairwise(cycles)) if cycles else 0
    assert len(clipped) >= 3 and sum(t % 10 != 0 for t in clipped) >= 2  # most fall between cycles
    assert summary["faults"]["tip_sensor_saturated"] == runs


def test_a_dead_handle_sensor_still_lets_the_limit_back_off(tmp_path: Path) -> None:
    # The operator leans into the slab past a 2 mN limit; then the handle sensor dies: the tool
    # holds, except that the limiter backs it off the slab (+z: the tool pushes the tissue -z).
    changes = {
        "sim.tissue": {"kind": "slab", "point": [0.0, 0.0, 0.1395], "normal": [0, 0, 1]},
        "scaling.limit": {"f_max": 0.002, "f_spring": 0.0004},
        "sim.tip_sensor": {"noise": 0.00025},  # a 2 mN limit along the shaft needs a finer axis than 2 mN
        "operator.script": [{"hold": 0.1}, {"move_by": [0.0, 0.0, -0.005], "speed": 0.005}],
        "faults": [{"kind": "handle_sensor_dead", "start": 1.0, "end": 1.4}],
    }
    path = session_variant(tmp_path, "membrane_peel", changes)
    _, record, events = run(path, tmp_path, 1.4)
    onset, _ = episode(events, "handle_sensor_dead")
    held = record["tool/twist_command"][onset + 1 : 1400]
    assert np.all(held[:, :2] == 0.0) and np.all(held[:, 2] >= 0.0)  # no motion but backing off
    assert np.linalg.norm(record["tissue/force"][onset:1400], axis=1).max() <= 1.1 * 0.002


def test_passivity_survives_a_non_finite_feedback(tmp_path: Path) -> None:
    fault = [{"kind": "non_finite_feedback", "start": 1.2, "end": 1.205}]
    path = session_variant(tmp_path, "surface_following", {"faults": fault, "scaling.feedback.gamma": 1000.0})
    _, record, _ = run(path, tmp_path, 2.0)
    assert np.all(np.isfinite(record["master/passivity_energy"][:2000]))
    assert np.any(record["master/passivity_damping"][1205:2000] > 0.0)  # still acting after it


def test_a_non_finite_joint_step_is_never_sent(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from teleop.controller import ConstrainedController

    step, calls = ConstrainedController.step, [0]

    def broken(self, q, targets):  # the solver answers NaN for cycles 500-504
        solution = step(self, q, targets)
        calls[0] += 1
        if 500 <= calls[0] - 1 < 505:
            return solution._replace(dq=np.full_like(solution.dq, np.nan))
        return solution

    monkeypatch.setattr(ConstrainedController, "step", broken)
    path = session_variant(tmp_path, "membrane_peel", {})
    summary, record, events = run(path, tmp_path, 0.8)
    assert episode(events, "non_finite_joint_step") == (500, 505)
    assert summary["faults"]["non_finite_joint_step"] == 1
    assert np.all(np.isfinite(record["tip/position"][:800]))
    held = record["tip/position"][501:505]
    assert np.ptp(held, axis=0).max() < 1e-6  # the servos hold the last setpoint meanwhile


def test_a_tip_sensor_bias_step_offsets_the_readings_with_an_episode(tmp_path: Path) -> None:
    # Noise-free readings, so the offset is exact: +2 mN on z from 0.5 s to 0.8 s, nothing else.
    bias = [{"kind": "tip_sensor_bias", "start": 0.5, "end": 0.8, "bias": [0.0, 0.0, 0.002]}]
    changes = {"sim.tip_sensor": {"noise": 0.0}, "session.seed": 4}
    clean = session_variant(tmp_path, "membrane_peel", changes, "clean")
    biased = session_variant(tmp_path, "membrane_peel", {**changes, "faults": bias}, "biased")
    _, reference, _ = run(clean, tmp_path, 0.5)  # before the window the runs are the same
    summary, record, events = run(biased, tmp_path, 1.0)
    assert episode(events, "tip_sensor_bias") == (500, 800)
    assert summary["faults"]["tip_sensor_bias"] == 1
    np.testing.assert_array_equal(record["tip/force_sensed"][:500], reference["tip/force_sensed"][:500])
    # In the window each reading is the exact tip force plus the bias (the sensor is read at the
    # tick's last physics step: the trace's exact force is that step's).
    window = slice(501, 800)
    offset = record["tip/force_sensed"][window] - record["tip/force_exact"][window]
    np.testing.assert_allclose(offset, np.tile([0.0, 0.0, 0.002], (299, 1)), atol=1e-12)
    after = slice(801, 1000)
    np.testing.assert_allclose(
        record["tip/force_sensed"][after], record["tip/force_exact"][after], atol=1e-12
    )


@pytest.mark.parametrize(
    ("entry", "key"),
    [
        ({"kind": "tip_sensor_bias", "start": 0.1, "end": 0.2}, "faults[0].bias"),
        ({"kind": "tip_sensor_bias", "start": 0.1, "end": 0.2, "bias": [0, 0]}, "faults[0].bias"),
        ({"kind": "tip_sensor_bias", "start": 0.1, "end": 0.2, "bias": [0, 0, "x"]}, "faults[0].bias[2]"),
        ({"kind": "slave_stall", "start": 0.1, "end": 0.2, "bias": [0, 0, 1]}, "faults[0].bias"),
    ],
)
def test_a_bias_belongs_to_the_bias_fault_alone(tmp_path: Path, entry: dict, key: str) -> None:
    from teleop.session import SessionConfigError

    path = session_variant(tmp_path, "membrane_peel", {"faults": [entry]})
    with pytest.raises(SessionConfigError, match=re.escape(key)):
        load_session(path)


def test_a_measured_tip_faster_than_the_bound_is_a_violation(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The plant's own motion is watched, not only the commands: the measured tip shifted 2 mm
    between ticks 399 and 400 (2 m/s against the peel's 50 mm/s bound, x 1.1) is one
    `tip_over_speed` episode from tick 400, cleared at 401 (it moves no more), and it makes the
    run unsafe."""
    from teleop.session.pipeline import RobotPipeline

    record_row = RobotPipeline.record

    def shifted(self, k, hand, tip_xyz, tip_quaternion):
        if k >= 400:
            tip_xyz = (tip_xyz[0] + 0.002, tip_xyz[1], tip_xyz[2])
        record_row(self, k, hand, tip_xyz, tip_quaternion)

    path = session_variant(tmp_path, "membrane_peel", {})
    nominal, _, _ = run(path, tmp_path, 0.6)
    assert nominal["faults"]["tip_over_speed"] == 0 and nominal["safety_violations"] == []
    monkeypatch.setattr(RobotPipeline, "record", shifted)
    summary, _, events = run(path, tmp_path, 0.6)
    assert episode(events, "tip_over_speed") == (400, 401)
    assert summary["faults"]["tip_over_speed"] == 1
    assert summary["safety_violations"] == ["tip_over_speed (1 episode)"]
