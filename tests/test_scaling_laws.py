"""Every scaling law against hand-computed values (seed slides 91-93)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from scaling import (
    AdmittanceParams,
    CooperativeScaler,
    FeedbackParams,
    FilterParams,
    LateralParams,
    LimitParams,
    ScalingError,
    cooperative_velocity,
    limit_distribution,
    local_minimization_velocity,
    saturate_norm,
    teleop_feedback_force,
    uforce_velocity,
)


def test_cooperative_and_uforce_velocity() -> None:
    np.testing.assert_allclose(cooperative_velocity([1.0, 0.0, -2.0], 0.01), [0.01, 0.0, -0.02])
    # 0.01 * ([1, 0, -2] - 500 * [0.001, 0, 0.002]) = 0.01 * [0.5, 0, -3]
    velocity = uforce_velocity([1.0, 0.0, -2.0], [0.001, 0.0, 0.002], 0.01, 500.0)
    np.testing.assert_allclose(velocity, [0.005, 0.0, -0.03], atol=1e-15)


def test_cooperative_scaling_is_translation_only() -> None:
    # The handle's torque does not turn the tool (the sensors measure force only), and the
    # rotational gains that did nothing are refused rather than silently ignored.
    scaler = CooperativeScaler(AdmittanceParams(alpha=0.01, gamma=500.0), FilterParams())
    twist = scaler.scale([1.0, 0.0, 0.0, 0.3, -0.2, 0.1])
    np.testing.assert_allclose(twist[3:], 0.0, atol=0)
    with pytest.raises(TypeError):
        AdmittanceParams(alpha=0.01, alpha_rotation=0.5)  # type: ignore[call-arg]


def test_norm_saturation_keeps_the_direction() -> None:
    force = np.array([3.0, 4.0, 0.0])
    saturated = saturate_norm(force, 2.5)
    np.testing.assert_allclose(saturated, [1.5, 2.0, 0.0])
    np.testing.assert_allclose(np.cross(saturated, force), 0.0, atol=1e-15)
    clipped = np.clip(force, -2.5, 2.5)  # what per-axis clipping would do: turns the force
    assert np.linalg.norm(np.cross(clipped / np.linalg.norm(clipped), force / 5.0)) > 0.1
    np.testing.assert_array_equal(saturate_norm([0.1, 0.2, 0.3], 2.5), [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(saturate_norm([0.0, 0.0, 0.0], 2.5), [0.0, 0.0, 0.0])


def test_teleop_feedback_rotates_scales_and_saturates() -> None:
    quarter_turn_z = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    params = FeedbackParams(gamma=500.0, max_force=3.3)
    # -500 * Rz(90) [1 mN, 0, 0] = [0, -0.5, 0] N
    np.testing.assert_allclose(
        teleop_feedback_force([0.001, 0, 0], quarter_turn_z, params), [0, -0.5, 0], atol=1e-15
    )
    big = teleop_feedback_force([0.006, 0.008, 0.0], np.eye(3), params)  # 5 N before saturation
    np.testing.assert_allclose(big, [-0.6 * 3.3, -0.8 * 3.3, 0.0], atol=1e-12)


def test_limit_distribution_follows_the_handle_force_and_survives_zero() -> None:
    np.testing.assert_allclose(limit_distribution([3.0, 0.0, -4.0], 0.01), [0.006, 0.0, 0.008])
    even = limit_distribution([0.0, 0.0, 0.0], 0.01)
    np.testing.assert_allclose(even, [0.01 / np.sqrt(3)] * 3)
    assert np.all(np.isfinite(even))


def test_limit_params_are_validated() -> None:
    with pytest.raises(ScalingError, match="f_spring"):
        LimitParams(f_max=0.001, f_spring=0.01)
    with pytest.raises(ScalingError, match="f_max"):
        LimitParams(f_max=0.0)
    with pytest.raises(ScalingError, match="sensitivity"):
        LateralParams(sensitivity=1.5)
    with pytest.raises(ScalingError, match="alpha"):
        AdmittanceParams(alpha=-1.0)


def test_local_minimization_magnifies_lateral_tip_force() -> None:
    params = LateralParams(gamma_lateral=1000.0, sensitivity=0.5)  # gamma_eff = 100 + 0.5 * 900 = 550
    velocity = local_minimization_velocity([1.0, 0.0, 0.0], [0.001, 0.0005, 0.0], 0.01, 100.0, params)
    # 0.01 * ([1, 0, 0] - 100 * [0.001, 0, 0] - 550 * [0, 0.0005, 0])
    np.testing.assert_allclose(velocity, [0.009, -0.00275, 0.0], atol=1e-15)


@given(
    handle=st.tuples(*[st.floats(-2, 2)] * 3),
    tip=st.tuples(*[st.floats(-0.02, 0.02)] * 3),
)
def test_sensitivity_zero_is_plain_uforce(handle, tip) -> None:
    plain = uforce_velocity(handle, tip, 0.01, 500.0)
    guided = local_minimization_velocity(handle, tip, 0.01, 500.0, LateralParams(sensitivity=0.0))
    np.testing.assert_allclose(guided, plain, atol=1e-15)
