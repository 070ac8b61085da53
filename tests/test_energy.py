"""Passivity properties: the piecewise spring and bias store energy, damping dissipates it."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st

from compliance import ComplianceFixture, Region, RegionFixture, SignedGains

SUBSTEPS = 2000

gain = st.floats(min_value=-800.0, max_value=0.0)
force = st.floats(min_value=-1.0, max_value=1.0)
corner = st.tuples(*[st.floats(min_value=-0.01, max_value=0.01)] * 3)


def loop_work(fixture, corners: np.ndarray, speed: float = 0.0) -> tuple[float, float]:
    """Work of the translational force along the closed polygon through `corners`, travelled at
    `speed` (m/s), by the midpoint rule; also the largest substep length."""
    work = 0.0
    longest = 0.0
    closed = np.vstack((corners, corners[:1]))
    for start, end in itertools.pairwise(closed):
        step = (end - start) / SUBSTEPS
        length = float(np.linalg.norm(step))
        longest = max(longest, length)
        velocity = speed * step / length if length > 0 else np.zeros(3)
        midpoints = start + (np.arange(SUBSTEPS) + 0.5)[:, None] * step
        count = len(midpoints)
        wrenches = fixture.evaluate_many(
            midpoints,
            np.broadcast_to(np.eye(3), (count, 3, 3)).copy(),
            np.broadcast_to(velocity, (count, 3)).copy(),
            np.zeros((count, 3)),
            count_timeout=False,
        )
        work += float(np.sum(wrenches[:, :3] @ step))
    return work, longest


@settings(max_examples=60, deadline=None)
@given(
    k_neg=st.tuples(gain, gain, gain),
    k_pos=st.tuples(gain, gain, gain),
    g_neg=st.tuples(force, force, force),
    g_pos=st.tuples(force, force, force),
    rpy=st.tuples(*[st.floats(-3.0, 3.0)] * 3),
    corners=st.lists(corner, min_size=2, max_size=6),
)
def test_spring_and_bias_do_no_net_work_on_closed_loops(k_neg, k_pos, g_neg, g_pos, rpy, corners) -> None:
    fixture = ComplianceFixture(
        "conservative",
        position_rotation=pin.rpy.rpyToMatrix(np.array(rpy)),
        position_origin=(0.001, -0.002, 0.0005),
        stiffness=SignedGains(k_neg, k_pos),
        bias=SignedGains(g_neg, g_pos),
    )
    points = np.array(corners)
    work, longest = loop_work(fixture, points)
    # Midpoint integration is exact on each affine piece; only a substep that crosses a
    # switching plane errs: by the bias jump times the substep, plus the stiffness kink times the
    # substep squared, once per plane and edge; the rest is rounding.
    jump = float(np.max(np.abs(np.array(g_pos) - np.array(g_neg))))
    kink = float(np.max(np.abs(np.array(k_pos) - np.array(k_neg))))
    bound = 3 * len(points) * (jump * longest + kink * longest**2) + 1e-11
    assert abs(work) <= bound


def test_loop_integrator_sees_a_curl() -> None:
    # Control for the test above: an active, antisymmetric spring is not conservative, and the
    # same integrator must measure its work, 2 k A per loop around area A.
    k = 300.0
    curl = np.zeros((6, 6))
    curl[0, 1], curl[1, 0] = -k, k
    fixture = RegionFixture("curl", [Region(stiffness=curl)], allow_active=True)
    square = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.01, 0.01, 0.0], [0.0, 0.01, 0.0]])
    work, _ = loop_work(fixture, square)
    np.testing.assert_allclose(work, 2 * k * 1e-4, rtol=1e-6)


@settings(max_examples=40, deadline=None)
@given(
    b_neg=st.tuples(*[st.floats(-5.0, -0.5)] * 3),
    b_pos=st.tuples(*[st.floats(-5.0, -0.5)] * 3),
    k=st.tuples(gain, gain, gain),
    speed=st.floats(0.01, 0.2),
    corners=st.lists(corner, min_size=2, max_size=5),
)
def test_negative_damping_dissipates_on_closed_loops(b_neg, b_pos, k, speed, corners) -> None:
    points = np.array(corners)
    perimeter = float(np.sum(np.linalg.norm(np.roll(points, -1, axis=0) - points, axis=1)))
    if perimeter < 1e-4:
        return
    fixture = ComplianceFixture("damped", stiffness=SignedGains(k, k), damping=SignedGains(b_neg, b_pos))
    work, _ = loop_work(fixture, points, speed)
    # Power is sum_i b_i v_i^2 <= -min|b| |v|^2, for a time perimeter / speed.
    least = min(min(abs(b) for b in b_neg), min(abs(b) for b in b_pos))
    assert work <= -least * speed * perimeter * (1 - 1e-6)
