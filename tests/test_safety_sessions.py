"""The safety promise on whole sessions: the configurations that ran away before are refused
with the reason or held within 1.1 x the limit, and a property test over the documented ranges,
in both modes, finds no run with a working sensor whose true tissue force, tip speed or
commands break their bounds (docs/safety.md)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from conftest import session_variant
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from teleop.cli import EXIT_SAFETY, main
from teleop.session import SessionConfigError, SessionErrors, load_session, run_session
from teleop.trace import read_events

HOLD = 1.1  # the true tissue force stays within this multiple of f_max
SPEED_TOLERANCE = 1.05  # the measured tip speed over its bound: the servo's overshoot


def true_peak(record: dict, ticks: int) -> float:
    return float(np.linalg.norm(record["tissue/force"][:ticks], axis=1).max())


def tip_speed(record: dict, ticks: int) -> float:
    return float(np.linalg.norm(np.diff(record["tip/position"][:ticks], axis=0), axis=1).max() / 0.001)


# The rows of the issue: small changes to the shipped teleoperated session that ran the slave
# away (peak true tissue force, 6 s, on the old main: 606 mN, 1.2 N, 2.15 N, 667 N, 25.8 N).
HELD_ROWS = {
    "f_max 1 mN": {"scaling.limit": {"f_max": 0.001, "f_spring": 0.0002}},
    "mapping scale 2": {"mapping.scale": 2.0},
    "master loop 200 Hz": {"session.master_loop_rate_hz": 200},
    "master loop 250 Hz, physics 4 kHz": {
        "session.master_loop_rate_hz": 250,
        "session.physics_rate_hz": 4000,
    },
    "feedback gamma 1000": {"scaling.feedback.gamma": 1000.0},
}


@pytest.mark.parametrize("changes", HELD_ROWS.values(), ids=HELD_ROWS.keys())
def test_what_ran_away_is_held_within_the_limit(tmp_path: Path, changes: dict) -> None:
    config = load_session(session_variant(tmp_path, "surface_following", changes))
    record: dict = {}
    summary = run_session(config, tmp_path / "row.rrd", duration=6.0, record=record)
    f_max = config.scaling.limit.f_max
    assert true_peak(record, 6000) <= HOLD * f_max
    assert tip_speed(record, 6000) <= config.sim.max_tip_speed * SPEED_TOLERANCE
    assert np.all(np.isfinite(record["tool/twist_command"][:6000]))
    assert summary["controller_failures"] == 0


REFUSED_ROWS = {
    "teleop f_max 0.5 mN": (
        "surface_following",
        {"scaling.limit": {"f_max": 0.0005, "f_spring": 0.0001}},
        "scaling.limit.f_max",
    ),
    "teleop f_max 0.1 mN": (
        "surface_following",
        {"scaling.limit": {"f_max": 0.0001, "f_spring": 0.00002}},
        "scaling.limit.f_max",
    ),
    "feedback gamma 1e5": ("surface_following", {"scaling.feedback.gamma": 1.0e5}, "scaling.feedback.gamma"),
    "cooperative alpha 1": ("membrane_peel", {"scaling.admittance.alpha": 1.0}, "scaling.admittance.alpha"),
    "cooperative limit 0.1 mN": (
        "membrane_peel",
        {"scaling.limit": {"f_max": 0.0001, "f_spring": 0.00002}},
        "scaling.limit.f_max",
    ),
    "cooperative sensor noise 10 mN": (
        "membrane_peel",
        {"sim.tip_sensor": {"noise": 0.01}},
        "scaling.limit.f_max",
    ),
    "a spring speed the slab cannot hold": (
        "surface_following",
        {"scaling.limit": {"f_max": 0.02, "f_spring": 0.004, "spring_speed": 0.2}},
        "scaling.limit.spring_speed",
    ),
    "a tip speed the arm cannot reach": (
        "surface_following",
        {"sim.robot": {"kind": "arm", "max_tip_speed": 2.0}},
        "sim.robot.max_tip_speed",
    ),
    "a master speed the slave cannot follow": (
        "surface_following",
        {"mapping.scale": 20.0},
        "operator.script[4].speed",
    ),
    # Found by the property test: at scale 2 the 1 mN slab's 0.2 mN band is crossed in about
    # one loop period (k v T = 7.19 N/m x 0.025 m/s x 1 ms = 0.18 mN), and a seed peaked at
    # 1.158 f_max. The band must take two periods to cross: at least 0.36 mN.
    "a spring band the approach crosses in one period": (
        "surface_following",
        {
            "scaling.limit": {"f_max": 0.001, "f_spring": 0.0002},
            "mapping.scale": 2.0,
            "operator.script": [{"hold": 0.1}, {"move_by": [0.0, 0.0, -0.02], "speed": 0.01}],
        },
        "scaling.limit.f_spring",
    ),
    "a stage speed above the robot's bound": (
        "membrane_peel",
        {"sim.robot": {"kind": "steady_hand", "max_tip_speed": 0.0005}},  # the script's: 1 mm/s
        "operator.script[1].speed",
    ),
}


@pytest.mark.parametrize(("name", "changes", "key"), REFUSED_ROWS.values(), ids=REFUSED_ROWS.keys())
def test_what_cannot_be_honoured_is_refused_with_the_reason(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, changes: dict, key: str
) -> None:
    path = session_variant(tmp_path, name, changes)
    with pytest.raises((SessionConfigError, *SessionErrors)) as refused:
        load_session(path)
    assert refused.value.key == key and str(path) in str(refused.value)
    assert "expected" in str(refused.value)
    assert main(["check", str(path)]) == 1
    assert main(["run", str(path), "--trace", str(tmp_path / "refused.rrd")]) == 1
    assert f"ERROR {path}: {key}" in capsys.readouterr().err
    assert not (tmp_path / "refused.rrd").exists()  # refused before the run


def test_a_limit_below_the_noise_runs_when_asked_to(tmp_path: Path) -> None:
    # 0.8 mN: under 4 noise SDs (1 mN), above the estimate's guard (0.58 mN).
    changes = {"scaling.limit": {"f_max": 0.0008, "f_spring": 0.00016, "allow_below_noise": True}}
    path = session_variant(tmp_path, "surface_following", changes)
    summary = run_session(load_session(path), tmp_path / "below.rrd", duration=0.5)
    assert summary["tip_force_limit_n"] == 0.0008 and summary["simulated_s"] == 0.5
    # Below the guard there is nothing left to hold, with the flag or without it.
    below = {"scaling.limit": {"f_max": 0.0005, "f_spring": 0.0001, "allow_below_noise": True}}
    with pytest.raises(
        SessionConfigError, match=r"scaling\.limit\.f_max: got 0\.0005, expected above 0\.000579 N"
    ):
        load_session(session_variant(tmp_path, "surface_following", below, "below"))


def test_a_dead_tip_sensor_is_loud(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Every reading missing (the old main held the tool the whole session, silently).
    path = session_variant(tmp_path, "membrane_peel", {"sim.tip_sensor": {"dropout_probability": 1.0}})
    trace = tmp_path / "dead.rrd"
    assert main(["run", str(path), "--trace", str(trace), "--duration", "1.0", "--json"]) == EXIT_SAFETY
    assert "SAFETY VIOLATION" in capsys.readouterr().err
    events = read_events(trace)
    assert [tick for tick, text in events if text.startswith("tip_sensor_dead (")] == [9]  # 10th miss


def test_the_tear_event_reports_the_tension_that_tore(tmp_path: Path) -> None:
    config = load_session(session_variant(tmp_path, "membrane_peel", {}))
    summary = run_session(config, tmp_path / "unlimited.rrd", limit=False)
    assert summary["tears"] == 1
    (text,) = [text for _, text in read_events(summary["trace"]) if text.startswith("membrane torn")]
    tension = float(text.split("torn at ")[1].split(" mN")[0])
    assert tension >= 9.0  # at or past the 9 mN tensile strength: the tension that tore it
    assert "tensile strength 9.00 mN" in text
    # Held to the file's limit, the run without limiting is a violation.
    assert summary["safety_violations"][0].startswith("sensed tip force over 1.1 x f_max")


# The property test: both modes over the documented ranges (docs/safety.md).
RATES = st.sampled_from([1000.0, 500.0, 250.0, 200.0, 125.0, 100.0])
CONTROLLER = st.sampled_from([1000.0, 500.0, 250.0])
PHYSICS = st.sampled_from([1000.0, 2000.0, 3000.0, 4000.0])
SENSOR = st.fixed_dictionaries(
    {
        "noise": st.just(0.00025),
        "range": st.just(0.05),  # a 50 mN tool, so that limits to 30 mN are measurable
        "dropout_probability": st.sampled_from([0.0, 0.05, 0.2]),
        "spike_probability": st.sampled_from([0.0, 0.005, 0.02]),
        "spike_magnitude": st.floats(0.001, 0.01),
    }
)
F_MAX = st.floats(0.001, 0.03)  # 4 noise SDs of a 0.25 mN sensor to 30 mN
# Sessions per property in CI; a longer hunt: VFTELEOP_SESSION_EXAMPLES=200 pytest ...
EXAMPLES = int(os.environ.get("VFTELEOP_SESSION_EXAMPLES", "20"))


def check_run(path: Path, tmp_path: Path, duration: float) -> None:
    """The promise: a configuration is refused before the run, or the run holds the limit and
    the speed bound. The strategies' ranges meet one refusal, a spring band too narrow for the
    script's approach (docs/safety.md, section 3); every other configuration is admitted."""
    try:
        config = load_session(path)
    except SessionConfigError as error:
        assert error.key == "scaling.limit.f_spring" and "two periods to cross" in str(error), error
        event("refused: the spring band is too narrow for the approach")
        return
    record: dict = {}
    summary = run_session(config, tmp_path / "property.rrd", duration=duration, record=record)
    ticks = round(duration * 1000)
    f_max = config.scaling.limit.f_max
    assert true_peak(record, ticks) <= HOLD * f_max, summary
    assert tip_speed(record, ticks) <= config.sim.max_tip_speed * SPEED_TOLERANCE
    assert np.all(np.isfinite(record["tool/twist_command"][:ticks]))
    if "master/command_after_safety" in record:
        assert np.all(np.isfinite(record["master/command_after_safety"][:ticks]))


# What both modes vary: the seed, the three rates, the limit (f_spring a fifth of it), the sensor.
COMMON = st.builds(
    lambda seed, master, controller, physics, f_max, sensor: {
        "session.seed": seed,
        "session.master_loop_rate_hz": master,
        "session.controller_rate_hz": controller,
        "session.physics_rate_hz": physics,
        "scaling.limit": {"f_max": f_max, "f_spring": f_max / 5},
        "sim.tip_sensor": sensor,
    },
    st.integers(0, 1000),
    RATES,
    CONTROLLER,
    PHYSICS,
    F_MAX,
    SENSOR,
)


@settings(max_examples=EXAMPLES, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(common=COMMON, scale=st.floats(0.05, 2.0), gamma=st.floats(100.0, 2000.0))
def test_teleoperation_holds_its_limit_everywhere(tmp_path, common, scale, gamma) -> None:
    # Press the slab and slide along it: the mapped press goes 1-40 mm deep, far past the limit.
    changes = {
        **common,
        "scaling.feedback.gamma": gamma,
        "mapping.scale": scale,
        "operator.script": [
            {"hold": 0.1},
            {"move_by": [0.0, 0.0, -0.02], "speed": 0.01},
            {"move_by": [0.01, 0.0, 0.0], "speed": 0.01},
        ],
    }
    check_run(session_variant(tmp_path, "surface_following", changes), tmp_path, 2.5)


SLAB = {"kind": "slab", "point": [0.0, 0.0, 0.1395], "normal": [0, 0, 1]}  # the shipped slab's law
MEMBRANE = {"kind": "membrane", "front": [0.002, 0.0, 0.139], "path": {"line": [1, 0, 0]}}  # the peel's


@settings(max_examples=EXAMPLES, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(common=COMMON, tissue=st.sampled_from([SLAB, MEMBRANE]))
def test_cooperative_control_holds_its_limit_everywhere(tmp_path, common, tissue) -> None:
    # Lean into the slab (down) or pull the flap (back and up), then sideways: far past the limit.
    direction = [0.0, 0.0, -0.01] if tissue is SLAB else [-0.01, 0.0, 0.004]
    changes = {
        **common,
        "sim.tissue": tissue,
        "operator.script": [
            {"hold": 0.1},
            {"move_by": direction, "speed": 0.005},
            {"move_by": [0.0, 0.005, 0.0], "speed": 0.005},
        ],
    }
    check_run(session_variant(tmp_path, "membrane_peel", changes), tmp_path, 2.5)
