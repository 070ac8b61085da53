"""The per-axis compliance fixture against slide 104, computed by hand in the tests."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import rotation_about, rotations, vector3
from hypothesis import given, settings
from hypothesis import strategies as st

from compliance import ActiveGainError, ComplianceFixture, FixtureError, SignedGains
from core.so3 import log3_many

R_C = pin.rpy.rpyToMatrix(0.3, -0.4, 1.1)
P_C = np.array([0.01, -0.02, 0.03])
R_O = pin.rpy.rpyToMatrix(-0.2, 0.5, 0.7)

# Distinct numbers on every axis and side, so a wrong branch or axis shows in the result.
K = SignedGains([-100.0, -200.0, -300.0], [-400.0, -500.0, -600.0])
B = SignedGains([-1.0, -2.0, -3.0], [-4.0, -5.0, -6.0])
G = SignedGains([0.1, 0.2, 0.3], [-0.4, -0.5, -0.6])
KO = SignedGains([-0.1, -0.2, -0.3], [-0.4, -0.5, -0.6])
BO = SignedGains([-0.01, -0.02, -0.03], [-0.04, -0.05, -0.06])
TAU = SignedGains([0.01, 0.02, 0.03], [-0.04, -0.05, -0.06])


def full_fixture(**overrides: object) -> ComplianceFixture:
    arguments: dict[str, object] = dict(
        position_rotation=R_C,
        position_origin=P_C,
        orientation_rotation=R_O,
        stiffness=K,
        damping=B,
        bias=G,
        orientation_stiffness=KO,
        orientation_damping=BO,
        torque_bias=TAU,
    )
    arguments.update(overrides)
    return ComplianceFixture("test", **arguments)  # type: ignore[arg-type]


def slide_104(q: np.ndarray, v: np.ndarray, k: SignedGains, b: SignedGains, g: SignedGains) -> np.ndarray:
    """The seed's pseudo-code, transcribed line by line."""
    h = np.zeros(3)
    for i in range(3):
        if q[i] <= 0:
            h[i] = g.negative[i] + k.negative[i] * q[i] + b.negative[i] * v[i]
        else:
            h[i] = g.positive[i] + k.positive[i] * q[i] + b.positive[i] * v[i]
    return h


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_each_position_branch_per_axis(axis: int, side: float) -> None:
    # The other axes sit clearly on the (-) side: at exactly 0, rounding would pick the side.
    q = np.full(3, -0.001)
    q[axis] = side * 0.004
    v = np.array([0.01, -0.02, 0.03])
    position = P_C + R_C @ q
    velocity = R_C @ v
    theta = np.full(3, -0.01)
    wrench = full_fixture().evaluate(position, R_O @ pin.exp3(theta), velocity, np.zeros(3))
    h = np.array([G.negative[j] + K.negative[j] * q[j] + B.negative[j] * v[j] for j in range(3)])
    if side < 0:
        h[axis] = G.negative[axis] + K.negative[axis] * q[axis] + B.negative[axis] * v[axis]
    else:
        h[axis] = G.positive[axis] + K.positive[axis] * q[axis] + B.positive[axis] * v[axis]
    np.testing.assert_allclose(wrench[:3], R_C @ h, rtol=0, atol=1e-12)
    np.testing.assert_allclose(wrench[3:], R_O @ (TAU.negative + KO.negative * theta), rtol=0, atol=1e-12)


def test_hand_computed_literal_case() -> None:
    fixture = ComplianceFixture(
        "floor",
        stiffness=SignedGains([0, 0, -500.0], [0, 0, 0]),
        damping=SignedGains([0, 0, -2.0], [0, 0, 0]),
        bias=SignedGains([0, 0, 0], [0, 0, -0.1]),
    )
    below = fixture.evaluate(np.array([0.0, 0.0, -0.002]), np.eye(3), np.array([0, 0, -0.01]), np.zeros(3))
    # 500 N/m * 2 mm + 2 N s/m * 10 mm/s = 1.0 + 0.02 N upward.
    np.testing.assert_allclose(below, [0, 0, 1.02, 0, 0, 0], atol=1e-12)
    above = fixture.evaluate(np.array([0.0, 0.0, 0.002]), np.eye(3), np.array([0, 0, -0.01]), np.zeros(3))
    np.testing.assert_allclose(above, [0, 0, -0.1, 0, 0, 0], atol=1e-12)


@pytest.mark.parametrize("axis", ["x", "y", "z"])
@pytest.mark.parametrize("angle", [-0.3, 0.3])
def test_rodrigues_torque_for_known_rotations(axis: str, angle: float) -> None:
    # R = R_o exp(theta): the Rodrigues vector of R_o^-1 R is theta itself.
    fixture = full_fixture()
    i = "xyz".index(axis)
    theta = np.full(3, -0.01)  # the other axes clearly on the (-) side
    theta[i] = angle
    rotation = R_O @ pin.exp3(theta)
    omega_in_orientation_frame = np.array([0.2, -0.1, 0.05])
    wrench = fixture.evaluate(P_C, rotation, np.zeros(3), R_O @ omega_in_orientation_frame)
    psi = TAU.negative + KO.negative * theta + BO.negative * omega_in_orientation_frame
    if angle <= 0:
        psi[i] = TAU.negative[i] + KO.negative[i] * angle + BO.negative[i] * omega_in_orientation_frame[i]
    else:
        psi[i] = TAU.positive[i] + KO.positive[i] * angle + BO.positive[i] * omega_in_orientation_frame[i]
    np.testing.assert_allclose(wrench[3:], R_O @ psi, atol=1e-12)


def test_rodrigues_vector_of_a_compound_rotation() -> None:
    theta = np.array([0.2, -0.5, 0.4])
    fixture = full_fixture(torque_bias=None, orientation_damping=None)
    wrench = fixture.evaluate(P_C, R_O @ pin.exp3(theta), np.zeros(3), np.zeros(3))
    psi = np.where(theta <= 0, KO.negative * theta, KO.positive * theta)
    np.testing.assert_allclose(wrench[3:], R_O @ psi, atol=1e-12)


@given(position=vector3, velocity=vector3, rotation=rotations(), omega=vector3)
def test_matches_transcribed_slide_104(position, velocity, rotation, omega) -> None:
    position = position * 0.01
    wrench = full_fixture().evaluate(position, rotation, velocity, omega)
    q = R_C.T @ (position - P_C)
    v = R_C.T @ velocity
    theta = pin.log3(R_O.T @ rotation)
    np.testing.assert_allclose(wrench[:3], R_C @ slide_104(q, v, K, B, G), atol=1e-12)
    np.testing.assert_allclose(wrench[3:], R_O @ slide_104(theta, R_O.T @ omega, KO, BO, TAU), atol=1e-12)


def test_timeout_acts_for_exactly_t_evaluations_and_refresh_rearms() -> None:
    fixture = full_fixture(timeout_cycles=3)
    pose = (P_C + R_C @ [0.0, 0.0, 0.01], np.eye(3), np.zeros(3), np.zeros(3))
    active = [np.any(fixture.evaluate(*pose)) for _ in range(5)]
    assert active == [True, True, True, False, False]
    assert fixture.remaining_cycles == 0
    fixture.refresh(2)
    assert [np.any(fixture.evaluate(*pose)) for _ in range(3)] == [True, True, False]
    fixture.refresh(None)
    assert all(np.any(fixture.evaluate(*pose)) for _ in range(100))
    assert fixture.remaining_cycles is None


def test_timeout_zero_is_silent_and_bad_timeouts_are_rejected() -> None:
    fixture = full_fixture(timeout_cycles=0)
    assert not np.any(fixture.evaluate(P_C, np.eye(3), np.ones(3), np.ones(3)))
    for bad in (-1, 1.5, True):
        with pytest.raises(FixtureError):
            full_fixture(timeout_cycles=bad)


def test_deadband_shrinks_the_error_but_keeps_the_branch() -> None:
    fixture = ComplianceFixture(
        "band",
        stiffness=SignedGains([-100.0] * 3, [-200.0] * 3),
        bias=SignedGains([0.5] * 3, [-0.5] * 3),
        deadband=[0.001, 0.002, 0.0],
    )
    inside = fixture.evaluate(np.array([0.0009, -0.0015, 0.0]), np.eye(3), np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(inside[:3], [-0.5, 0.5, 0.5], atol=1e-12)  # springs silent, biases act
    beyond = fixture.evaluate(np.array([0.003, -0.005, 0.001]), np.eye(3), np.zeros(3), np.zeros(3))
    expected = [-0.5 - 200.0 * 0.002, 0.5 - 100.0 * -0.003, -0.5 - 200.0 * 0.001]
    np.testing.assert_allclose(beyond[:3], expected, atol=1e-12)


def test_orientation_deadband() -> None:
    fixture = ComplianceFixture(
        "band", orientation_stiffness=SignedGains.symmetric([-1.0] * 3), orientation_deadband=[0.1, 0.1, 0.1]
    )
    small = fixture.evaluate(np.zeros(3), rotation_about("x", 0.05), np.zeros(3), np.zeros(3))
    assert not np.any(small)
    large = fixture.evaluate(np.zeros(3), rotation_about("x", 0.3), np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(large[3:], [-0.2, 0, 0], atol=1e-12)


def test_damping_opposes_velocity_on_its_side() -> None:
    fixture = ComplianceFixture("damper", damping=SignedGains([-3.0] * 3, [-7.0] * 3))
    velocity = np.array([0.1, -0.2, 0.3])
    below = fixture.evaluate(np.array([-0.01] * 3), np.eye(3), velocity, np.zeros(3))
    above = fixture.evaluate(np.array([0.01] * 3), np.eye(3), velocity, np.zeros(3))
    np.testing.assert_allclose(below[:3], -3.0 * velocity, atol=1e-12)
    np.testing.assert_allclose(above[:3], -7.0 * velocity, atol=1e-12)


@pytest.mark.parametrize(
    "gains",
    [
        {"stiffness": SignedGains([0, 0, 1.0], [0, 0, 0])},
        {"damping": SignedGains([0, 0, 0], [0.5, 0, 0])},
        {"orientation_stiffness": SignedGains([0, 0, 0], [0, 0.1, 0])},
        {"orientation_damping": SignedGains([0.1, 0, 0], [0, 0, 0])},
    ],
)
def test_active_gains_need_allow_active(gains: dict) -> None:
    with pytest.raises(ActiveGainError, match="allow_active"):
        ComplianceFixture("active", **gains)
    assert ComplianceFixture("active", allow_active=True, **gains) is not None


def test_rejects_bad_frames_and_vectors() -> None:
    with pytest.raises(ValueError, match="rotation"):
        ComplianceFixture("bad", position_rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(FixtureError, match="translation"):
        ComplianceFixture("bad", position_origin=[0.0, np.nan, 0.0])
    with pytest.raises(FixtureError, match="deadband"):
        ComplianceFixture("bad", deadband=[-0.1, 0.0, 0.0])
    with pytest.raises(FixtureError):
        SignedGains([1.0, 2.0], [0.0, 0.0, 0.0])


@given(st.lists(rotations(), min_size=1, max_size=20))
def test_batched_log3_matches_pinocchio(rotation_list) -> None:
    stacked = np.array(rotation_list)
    expected = np.array([pin.log3(r) for r in rotation_list])
    np.testing.assert_allclose(log3_many(stacked), expected, atol=1e-10)


def test_batched_log3_near_identity_and_pi() -> None:
    cases = [pin.exp3(np.array([1e-7, -2e-7, 3e-8])), pin.exp3(np.array([0.0, np.pi - 1e-4, 0.0]))]
    cases.append(pin.exp3((np.pi - 2e-4) * np.array([1.0, 2.0, -2.0]) / 3.0))
    for rotation in cases:
        np.testing.assert_allclose(log3_many(rotation[None])[0], pin.log3(rotation), atol=1e-8)


@settings(max_examples=50)
@given(
    positions=st.lists(vector3, min_size=1, max_size=30),
    seed=st.integers(0, 2**32 - 1),
    timeout=st.one_of(st.none(), st.integers(0, 40)),
)
def test_vectorised_equals_looped(positions, seed, timeout) -> None:
    rng = np.random.default_rng(seed)
    count = len(positions)
    P = np.array(positions) * 0.01
    R = np.array([pin.exp3(rng.normal(size=3)) for _ in range(count)])
    V, W = rng.normal(size=(count, 3)), rng.normal(size=(count, 3))
    looped_fixture = full_fixture(timeout_cycles=timeout, deadband=[0.001, 0.0, 0.002])
    batched_fixture = full_fixture(timeout_cycles=timeout, deadband=[0.001, 0.0, 0.002])
    looped = np.array([looped_fixture.evaluate(P[i], R[i], V[i], W[i]) for i in range(count)])
    # Forces agree to rounding; torques to 1e-10 because near pi the batched log3 and
    # pinocchio's take different (both valid) roads through an ill-conditioned inverse.
    batched = batched_fixture.evaluate_many(P, R, V, W)
    np.testing.assert_allclose(batched[:, :3], looped[:, :3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(batched[:, 3:], looped[:, 3:], rtol=0, atol=1e-10)
    assert batched_fixture.remaining_cycles == looped_fixture.remaining_cycles
