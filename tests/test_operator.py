"""The scripted operator: jerk-limited targets, the hand impedance, tremor band, script parsing."""

from __future__ import annotations

import numpy as np
import pytest

from sims.errors import SimConfigError
from sims.operator import HandParams, ScriptedOperator, parse_script

DT = 1e-3


def run(operator: ScriptedOperator, ticks: int) -> np.ndarray:
    targets = []
    for _ in range(ticks):
        operator.step(np.zeros(3), np.zeros(3))
        targets.append(operator.target.copy())
    return np.array(targets)


def test_targets_are_jerk_limited_and_reach_the_goal() -> None:
    params = HandParams(max_velocity=0.01, max_acceleration=0.1, max_jerk=2.0, tremor_amplitude=0.0)
    script = parse_script([{"move_by": [0.01, 0.0, 0.0]}, {"hold": 0.1}], "s.yaml", np.zeros(3))
    targets = run(ScriptedOperator(script, np.zeros(3), params, seed=0), 3000)
    np.testing.assert_allclose(targets[-1], [0.01, 0, 0], atol=1e-12)
    velocity = np.diff(targets[:, 0]) / DT
    acceleration = np.diff(velocity) / DT
    jerk = np.diff(acceleration) / DT
    assert velocity.max() <= 0.01 + 1e-9
    assert np.abs(acceleration).max() <= 0.1 + 1e-6
    assert np.abs(jerk).max() <= 2.0 * 1.01


def test_hand_is_an_impedance_with_delay_and_push() -> None:
    params = HandParams(stiffness=200.0, damping=5.0, tremor_amplitude=0.0, reaction_delay=0.01)
    script = parse_script([{"push": [0.0, 0.0, -0.5], "duration": 0.1}], "s.yaml", np.zeros(3))
    operator = ScriptedOperator(script, np.zeros(3), params, seed=0)
    wrench = operator.step(np.array([0.001, 0.0, 0.0]), np.array([0.01, 0.0, 0.0]))
    np.testing.assert_allclose(wrench[:3], [200.0 * -0.001 + 5.0 * -0.01, 0.0, -0.5])


def test_tremor_is_in_the_physiological_band() -> None:
    params = HandParams(tremor_amplitude=1e-4, reaction_delay=0.0)
    script = parse_script([{"hold": 5.0}], "s.yaml", np.zeros(3))
    operator = ScriptedOperator(script, np.zeros(3), params, seed=3)
    forces = np.array([operator.step(np.zeros(3), np.zeros(3))[0] for _ in range(4096)])
    spectrum = np.abs(np.fft.rfft(forces)) ** 2
    frequencies = np.fft.rfftfreq(len(forces), DT)
    band = (frequencies >= 7.5) & (frequencies <= 12.5)
    assert spectrum[band].sum() > 0.95 * spectrum.sum()
    rms = np.sqrt(np.mean((forces / params.stiffness) ** 2))
    assert rms == pytest.approx(1e-4, rel=0.3)


def test_follow_and_peel_segments() -> None:
    script = parse_script(
        [
            {"follow": [[0.01, 0, 0], [0.01, 0.01, 0]], "speed": 0.01},
            {"peel": [0, 0, 2.0], "distance": 0.003},
        ],
        "s.yaml",
        np.zeros(3),
    )
    assert [s.kind for s in script] == ["move", "move", "move"]
    np.testing.assert_allclose(script[-1].target, [0.01, 0.01, 0.003])


@pytest.mark.parametrize(
    ("entry", "key"),
    [
        ({"walk": 1.0}, "operator.script[0]"),
        ({"hold": -1.0}, "operator.script[0].hold"),
        ({"move_by": [0, 0]}, "operator.script[0].move_by"),
        ({"move_by": [0, 0, 0.01], "speed": 0}, "operator.script[0].speed"),
        ({"peel": [0, 0, 0], "distance": 0.01}, "operator.script[0].peel"),
        ({"peel": [0, 0, 1]}, "operator.script[0].distance"),
        ({"hold": 1.0, "speed": 2.0}, "operator.script[0].speed"),
    ],
)
def test_script_errors_name_the_key(entry: dict, key: str) -> None:
    with pytest.raises(SimConfigError) as raised:
        parse_script([entry], "s.yaml", np.zeros(3))
    assert raised.value.key == key
