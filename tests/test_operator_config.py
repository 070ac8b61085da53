"""The operator's section of a session file: subjects (sims/subjects.py), the hand's new keys,
the wire and the pushes the admission refuses."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import session_variant

from sims.hand import HandParams
from sims.subjects import FACTOR_2, FACTOR_4, SPREAD, subject_hand
from teleop.session import SessionConfigError, load_session


def test_a_subject_is_the_same_for_the_same_number_and_differs_between_numbers() -> None:
    assert subject_hand(3) == subject_hand(3)
    assert subject_hand(3) != subject_hand(4)
    assert set(subject_hand(0)) == set(SPREAD)


def test_subjects_are_lognormal_around_the_defaults_with_their_spread() -> None:
    drawn = [subject_hand(n) for n in range(4000)]
    base = HandParams()
    for name, spread in SPREAD.items():
        logs = np.log([d[name] / getattr(base, name) for d in drawn])
        # 4000 draws: the mean's SD is spread / 63, the SD's about spread / 89
        assert abs(np.mean(logs)) < 4 * spread / math.sqrt(len(logs))
        assert np.std(logs) == pytest.approx(spread, rel=0.05)
    tremor = np.array([d["tremor_amplitude"] for d in drawn])
    delay = np.array([d["visual_delay"] for d in drawn])
    # the central 95 %: tremor 50-200 um (a factor of 4), delay 0.106-0.212 s (a factor of 2)
    assert np.mean((tremor > 50e-6) & (tremor < 200e-6)) == pytest.approx(0.95, abs=0.015)
    low, high = 0.15 / math.sqrt(2), 0.15 * math.sqrt(2)
    assert np.mean((delay > low) & (delay < high)) == pytest.approx(0.95, abs=0.015)
    assert pytest.approx(2 * FACTOR_2) == FACTOR_4


def test_a_session_subject_draws_the_hand_and_explicit_keys_override(tmp_path: Path) -> None:
    changes = {"operator.subject": 7, "operator.hand": {"stiffness": 150.0, "visual_delay": 0.12}}
    config = load_session(session_variant(tmp_path, "skull_path_tracing", changes))
    drawn = subject_hand(7)
    assert config.subject == 7
    assert config.hand.visual_delay == 0.12  # the file's key wins
    assert config.hand.tremor_amplitude == drawn["tremor_amplitude"]
    assert config.hand.drift_sigma == drawn["drift_sigma"]
    assert config.hand.speed_factor == drawn["speed_factor"]
    assert config.hand.stiffness == 150.0
    plain = load_session(session_variant(tmp_path, "skull_path_tracing", {}, "plain"))
    assert plain.subject is None and plain.hand.tremor_amplitude == HandParams().tremor_amplitude


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"operator.subject": -1}, "operator.subject"),
        ({"operator.subject": 1.5}, "operator.subject"),
        ({"operator.subject": True}, "operator.subject"),
        ({"operator.subject": 2**40}, "operator.subject"),
        ({"operator.hand": {"force_ceiling": 0.0}}, "operator.hand.force_ceiling"),
        ({"operator.hand": {"force_ceiling": 1000.0}}, "operator.hand.force_ceiling"),
        ({"operator.hand": {"visual_delay": -0.1}}, "operator.hand.visual_delay"),
        ({"operator.hand": {"drift_sigma": -1e-3}}, "operator.hand.drift_sigma"),
        ({"operator.hand": {"drift_time_constant": 0.01}}, "operator.hand.drift_time_constant"),
        ({"operator.hand": {"tremor_amplitude": 0.01}}, "operator.hand.tremor_amplitude"),
        ({"operator.hand": {"correction_gain": -1.0}}, "operator.hand.correction_gain"),
        ({"operator.hand": {"correction_speed": -1.0}}, "operator.hand.correction_speed"),
        ({"operator.hand": {"speed_accuracy": "yes"}}, "operator.hand.speed_accuracy"),
        ({"operator.hand": {"accuracy": 0.0}}, "operator.hand.accuracy"),
        ({"operator.hand": {"speed_factor": 0.0}}, "operator.hand.speed_factor"),
        ({"operator.hand": {"reflexes": 1.0}}, "operator.hand.reflexes"),
    ],
)
def test_bad_operator_keys_are_refused_by_name(tmp_path: Path, changes: dict, key: str) -> None:
    with pytest.raises(SessionConfigError) as raised:
        load_session(session_variant(tmp_path, "skull_path_tracing", changes))
    assert raised.value.key == key


def test_a_wire_is_traced_only_on_the_skull_and_in_cooperative_mode(tmp_path: Path) -> None:
    script = [{"trace_path": "wire"}]
    with pytest.raises(SessionConfigError) as raised:
        load_session(
            session_variant(tmp_path, "sinus_forbidden_region", {"operator.script": script}, "sinus")
        )
    assert raised.value.key == "operator.script[0].trace_path"
    assert "skull" in raised.value.expected
    with pytest.raises(SessionConfigError) as raised:
        load_session(session_variant(tmp_path, "surface_following", {"operator.script": script}, "teleop"))
    assert raised.value.key == "operator.script[0].trace_path"


def test_a_push_above_the_hand_force_ceiling_is_refused(tmp_path: Path) -> None:
    changes = {"operator.hand": {"force_ceiling": 1.0}, "operator.script": [{"push": [0.0, 0.8, -0.8]}]}
    with pytest.raises(SessionConfigError) as raised:
        load_session(session_variant(tmp_path, "skull_path_tracing", changes))
    assert raised.value.key == "operator.script[0].push"
    assert "force_ceiling" in raised.value.expected
    changes["operator.script"] = [{"push": [0.0, 0.7, -0.7]}]  # 0.99 N: within it
    load_session(session_variant(tmp_path, "skull_path_tracing", changes, "within"))


def test_the_correction_counts_in_the_hand_speed_the_admission_checks(tmp_path: Path) -> None:
    # steady hand: 0.05 m/s. A path at 0.049 m/s passes alone, not with a 2 mm/s correction.
    script = [{"trace_path": [[0.01, 0.0, 0.14]], "speed": 0.049}]
    hand = {"max_velocity": 0.05, "correction_speed": 0.0}
    load_session(
        session_variant(tmp_path, "skull_path_tracing", {"operator.script": script, "operator.hand": hand})
    )
    hand["correction_speed"] = 0.002
    with pytest.raises(SessionConfigError) as raised:
        load_session(
            session_variant(
                tmp_path, "skull_path_tracing", {"operator.script": script, "operator.hand": hand}, "fast"
            )
        )
    assert raised.value.key == "operator.script[0].speed"
    assert "at most 0.048 m/s" in raised.value.expected


def test_the_operator_traces_the_wire_it_sees_the_registered_one(tmp_path: Path) -> None:
    from types import SimpleNamespace

    from sims.script import seen_wire, wire_ahead
    from teleop.session.build import Session

    changes = {"sim.registration": {"fiducial_error": 0.0005, "seed": 2}}
    config = load_session(session_variant(tmp_path, "skull_path_tracing", changes))
    true = config.sim.phantom_geometry()
    registered = config.sim.known_phantom(true)
    start = np.array([0.0, 0.0, 0.14])
    session = SimpleNamespace(config=config, phantom=true, registered=registered, seed=0)
    operator = Session.operator_from(session, start)  # type: ignore[arg-type]
    (path,) = [segment for segment in operator.plan.segments if segment.kind == "path"]
    expected = wire_ahead(seen_wire(registered.geometry, 0.003), start, 0.03)
    np.testing.assert_allclose(path.points, np.vstack([start, expected]), rtol=0, atol=1e-15)
    moved = np.linalg.norm(seen_wire(registered.geometry, 0.003) - seen_wire(true, 0.003), axis=1)
    assert moved.min() > 1e-6  # the registered wire is not the true one: the operator sees the model
