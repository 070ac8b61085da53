"""The `scaling:` session section: defaults, building each mode, errors with key paths."""

from __future__ import annotations

import numpy as np
import pytest

from core.config import Rates
from scaling import CooperativeScaler, ScalingConfigError, ScalingError, TeleopScaler, parse_scaling


def test_cooperative_section_builds_the_configured_pipeline() -> None:
    config = parse_scaling(
        {
            "mode": "cooperative",
            "admittance": {"alpha": 0.01, "gamma": 500.0},
            "limit": {"f_max": 0.0075, "f_spring": 0.0015, "spring_speed": 0.05},
            "local_minimization": {"gamma_lateral": 2000.0, "sensitivity": 0.5},
            "filter": {"measurement_noise": 0.0003, "max_misses": 20},
        },
        "session.yaml",
        rates=Rates(tick_hz=500.0),
    )
    scaler = config.build()
    assert isinstance(scaler, CooperativeScaler)
    assert config.filter.rate_hz == 500.0 and config.filter.max_misses == 20
    assert config.limit.f_max == 0.0075 and config.lateral.sensitivity == 0.5
    # Far from any limit and with no tip force: plain admittance, 0.01 m/(s N) * 1 N.
    scaler.step(np.zeros(6), np.zeros(3))
    twist = scaler.step(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), np.zeros(3))
    np.testing.assert_allclose(twist[:3], [0.0, 0.0, 0.01], atol=1e-12)
    assert scaler.limiter.spring_speed == 0.05


def test_limit_keys_spring_speed_and_below_noise() -> None:
    auto = parse_scaling(
        {"limit": {"f_max": 0.007, "spring_speed": None, "allow_below_noise": True}}, "s.yaml"
    )
    assert auto.limit.spring_speed is None and auto.limit.allow_below_noise is True
    # Left to the session: a scaler cannot be built without a spring speed.
    with pytest.raises(ScalingError, match="spring_speed"):
        auto.build()
    assert auto.build(spring_speed=0.002).limiter.spring_speed == 0.002
    with pytest.raises(
        ScalingConfigError, match=r"scaling\.limit\.allow_below_noise: got 1, expected true or false"
    ):
        parse_scaling({"limit": {"allow_below_noise": 1}}, "s.yaml")
    with pytest.raises(ScalingConfigError, match=r"scaling\.limit\.spring_speed"):
        parse_scaling({"limit": {"spring_speed": -0.001}}, "s.yaml")


def test_teleop_section_and_defaults() -> None:
    config = parse_scaling({"mode": "teleop", "feedback": {"gamma": 300.0, "max_force": 3.3}}, "s.yaml")
    assert isinstance(config.build(), TeleopScaler)
    assert config.limit is None
    assert parse_scaling({}, "s.yaml").mode == "cooperative"


@pytest.mark.parametrize(
    ("section", "key"),
    [
        ({"mode": "telepathy"}, "scaling.mode"),
        ({"admitance": {}}, "scaling.admitance"),
        ({"admittance": {"alpha": "fast"}}, "scaling.admittance.alpha"),
        ({"admittance": {"alpha": -0.01}}, "scaling.admittance.alpha"),
        ({"limit": {"f_max": 0.001, "f_spring": 0.01}}, "scaling.limit.f_spring"),
        ({"limit": {"fmax": 0.001}}, "scaling.limit.fmax"),
        ({"filter": {"max_misses": 2.5}}, "scaling.filter.max_misses"),
        ({"local_minimization": {"sensitivity": 2.0}}, "scaling.local_minimization.sensitivity"),
        ({"mode": "teleop", "local_minimization": {}}, "scaling.local_minimization"),
        ({"feedback": {"max_force": 0.0}}, "scaling.feedback.max_force"),
        ([1, 2], "scaling"),
    ],
)
def test_errors_name_the_key(section: object, key: str) -> None:
    with pytest.raises(ScalingConfigError) as raised:
        parse_scaling(section, "session.yaml")
    assert raised.value.key == key
    assert str(raised.value).startswith(f"session.yaml: {key}: got")


def test_rotational_admittance_keys_are_refused() -> None:
    # alpha_rotation / gamma_rotation did nothing (the session zeroed the handle torques): a
    # file that sets them is told so, not left to believe they act.
    for key in ("alpha_rotation", "gamma_rotation"):
        data = {"mode": "cooperative", "admittance": {"alpha": 0.004, key: 0.2}}
        with pytest.raises(ScalingConfigError, match=key):
            parse_scaling(data, "session.yaml")
