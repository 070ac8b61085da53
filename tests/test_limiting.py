"""Tip-force limiting on intent (seed slide 93, scaling/limiting.py): hand-computed values, the
float kernel against its readable reference, and the properties the safety promise rests on."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from scaling import LimitParams, ScalingError, limit_distribution, limit_velocity
from scaling.limiting import TipForceLimiter, guard_for, limit_axis, limit_axis_reference

PARAMS = LimitParams(f_max=0.01, f_spring=0.002)


@pytest.mark.parametrize(
    ("tip_force_z", "spring_speed", "expected_vz"),
    [
        (-0.004, 0.01, -0.01),  # margin 6 mN: factor 1, envelope 0.01 * 3 = 0.03 m/s: unchanged
        (-0.004, 0.002, -0.006),  # a slow spring: the envelope 0.002 * 6 / 2 = 0.006 m/s binds
        (-0.009, 0.01, -0.005),  # margin 1 mN: factor 0.5 on the 0.01 m/s intent
        (-0.010, 0.01, 0.0),  # at the limit: stops
        (-0.011, 0.01, 0.005),  # 1 mN above: backs off at 0.01 * 1 / 2 = 0.005 m/s
        (-0.050, 0.01, 0.01),  # far above: backs off at the spring speed, no faster
        (-0.050, 0.003, 0.003),  # ... whatever the intent: the spring speed bounds it
    ],
)
def test_virtual_spring_on_a_loading_axis(
    tip_force_z: float, spring_speed: float, expected_vz: float
) -> None:
    # Pushing down (-z) into tissue: the tip pushes the tissue down too, so the axis loads.
    velocity = limit_velocity(
        [0.0, 0.0, -0.01], [0.0, 0.0, tip_force_z], [0.0, 0.0, -1.0], PARAMS, spring_speed
    )
    np.testing.assert_allclose(velocity, [0.0, 0.0, expected_vz], atol=1e-15)


def test_a_large_pose_error_never_becomes_a_large_backward_speed() -> None:
    # The intent of a 140 mm pose error over 1 ms is 140 m/s: above the limit the tip still backs
    # off at the spring speed along the force's unloading direction, never along -intent.
    huge = limit_velocity([0.0, 0.0, -140.0], [0.0, 0.0, -0.02], [0.0, 0.0, -1.0], PARAMS, 0.004)
    np.testing.assert_allclose(huge, [0.0, 0.0, 0.004])
    # A lateral intent over the limit: the backing axis moves by the force's sign, not the intent's.
    lateral = limit_velocity([140.0, 0.0, 0.0], [0.0, 0.0, -0.02], [1.0, 0.0, 0.0], PARAMS, 0.004)
    assert lateral[2] == pytest.approx(0.004)


def test_unloading_motion_is_never_slowed() -> None:
    velocity = limit_velocity([0.0, 0.0, 0.01], [0.0, 0.0, -0.02], [0.0, 0.0, -1.0], PARAMS, 0.004)
    np.testing.assert_allclose(velocity, [0.0, 0.0, 0.01])  # faster than the back-off: kept
    slow = limit_velocity([0.0, 0.0, 0.001], [0.0, 0.0, -0.02], [0.0, 0.0, -1.0], PARAMS, 0.004)
    np.testing.assert_allclose(slow, [0.0, 0.0, 0.004])  # slower: out at least at the back-off


def test_a_force_below_the_noise_floor_has_no_direction() -> None:
    # 0.2 mN on z with a 0.3 mN floor: z counts as unloaded, so motion either way may load it.
    up = limit_velocity([0.0, 0.0, 0.01], [0.0, 0.0, -0.0002], [0.0, 0.0, 1.0], PARAMS, 0.01, 0.0003)
    down = limit_velocity([0.0, 0.0, -0.01], [0.0, 0.0, -0.0002], [0.0, 0.0, -1.0], PARAMS, 0.01, 0.0003)
    assert up[2] == pytest.approx(0.01) and down[2] == pytest.approx(-0.01)
    # An axis whose share (0) is below its unmeasurable force holds: no direction to back off in.
    held = limit_velocity([0.01, 0.0, 0.0], [0.0, 0.0, 0.0002], [1.0, 0.0, 0.0], PARAMS, 0.01, 0.0003)
    np.testing.assert_allclose(held, [0.01, 0.0, 0.0])


def test_the_guard_lowers_the_limit_the_estimate_is_held_to() -> None:
    # 4 SDs of a 0.5 mN estimate (2 mN) less the 10 % margin of 10 mN (1 mN): a 1 mN guard.
    assert guard_for(0.01, 0.0005) == pytest.approx(0.001)
    assert guard_for(0.01, 0.0001) == 0.0  # the margin covers 4 SDs: no guard
    limiter = TipForceLimiter(PARAMS, spring_speed=0.01, noise_floor=0.0003, guard=0.001)
    assert limiter.f_max == pytest.approx(0.009)
    limiter.limit((0.0, 0.0, -0.01), (0.0, 0.0, -0.009), (0.0, 0.0, -1.0), (0.0, 0.0, 0.0))
    assert limiter.factors[2] == pytest.approx(0.0) and limiter.limited and not limiter.backing_off
    with pytest.raises(ScalingError, match="guard"):
        TipForceLimiter(PARAMS, spring_speed=0.01, noise_floor=0.0003, guard=0.01)


def test_limit_distribution_follows_the_intent_and_survives_zero() -> None:
    np.testing.assert_allclose(limit_distribution([3.0, 0.0, -4.0], 0.01), [0.006, 0.0, 0.008])
    even = limit_distribution([0.0, 0.0, 0.0], 0.01)
    np.testing.assert_allclose(even, [0.01 / np.sqrt(3)] * 3)


floats = st.floats(-1.0, 1.0, allow_subnormal=True)
forces = st.floats(-0.05, 0.05, allow_subnormal=True)
# One axis of the law: every argument of limit_axis over its range.
AXIS = {
    "velocity": floats,
    "force": forces,
    "held": forces,
    "limit": st.floats(0.0, 0.03),
    "f_spring": st.floats(1e-5, 0.01),
    "spring_speed": st.floats(1e-4, 0.5),
    "noise_floor": st.floats(0.0, 0.001),
}


@given(**AXIS)
# Velocity times tip force underflows to 0 here: a sign test by product misreads it as loading.
@example(
    velocity=-4e-165,
    force=4.452872400602051e-163,
    held=0.0,
    limit=0.0,
    f_spring=0.001,
    spring_speed=0.01,
    noise_floor=0.0,
)
def test_kernel_agrees_with_the_reference(
    velocity, force, held, limit, f_spring, spring_speed, noise_floor
) -> None:
    fast, _ = limit_axis(velocity, force, held, limit, f_spring, spring_speed, noise_floor)
    slow = limit_axis_reference(velocity, force, held, limit, f_spring, spring_speed, noise_floor)
    assert fast == pytest.approx(slow, rel=1e-12, abs=1e-300)


@given(**AXIS)
def test_what_the_law_never_does(velocity, force, held, limit, f_spring, spring_speed, noise_floor) -> None:
    out = limit_axis_reference(velocity, force, held, limit, f_spring, spring_speed, noise_floor)
    measurable = abs(force) > noise_floor
    loads = out * force > 0.0 or (not measurable and out != 0.0)
    margin = limit - max(abs(force), abs(held))  # what a loading motion may use
    if loads:
        assert margin >= 0.0  # never loads an axis over its limit
        assert abs(out) <= abs(velocity)  # no gain above the operator's command
        assert abs(out) <= spring_speed * margin / f_spring * (1 + 1e-12)  # within the envelope
    else:
        assert abs(out) <= max(abs(velocity), spring_speed)  # a back-off is bounded
    over = limit - abs(force)  # the estimate's own margin: the back-off's
    if over < 0.0 and measurable:
        assert out * force <= 0.0  # over the limit: out along the unloading direction
        assert abs(out) >= spring_speed * min(-over / f_spring, 1.0) * (1 - 1e-12)  # at least the back-off


@given(
    velocity=st.tuples(floats, floats, floats),
    force=st.tuples(forces, forces, forces),
    held=st.tuples(forces, forces, forces),
    intent=st.tuples(floats, floats, floats),
    f_max=st.floats(0.001, 0.03),
    share=st.floats(0.05, 1.0),
)
def test_the_three_axes_run_the_kernel(velocity, force, held, intent, f_max, share) -> None:
    params = LimitParams(f_max=f_max, f_spring=f_max * share)
    limiter = TipForceLimiter(params, spring_speed=0.01, noise_floor=0.0)
    fast = limiter.limit(velocity, force, intent, held)
    slow = limit_velocity(velocity, force, intent, params, 0.01, held=np.array(held))
    np.testing.assert_allclose(fast, slow, rtol=1e-9, atol=1e-12)  # the shares round differently
    assert math.isclose(float(np.linalg.norm(limiter.limits)), f_max, rel_tol=1e-9)


def _load(out: float, force: float, noise_floor: float) -> float:
    """How fast `out` loads the tip as the estimate says (any motion, where it has no direction)."""
    return out * math.copysign(1.0, force) if abs(force) > noise_floor else abs(out)


@given(**AXIS)
# The review's case: a measurable +1 mN estimate, a -5 mN reading rejected and held: it backed
# the tip off at the spring speed with no command at all.
@example(
    velocity=0.0,
    force=0.001,
    held=-0.005,
    limit=0.0046,
    f_spring=0.00095,
    spring_speed=0.0099,
    noise_floor=0.00047,
)
# The soak's case (seed 13, session 771): a +2.5 mN spike held while the estimate (-0.45 mN) was
# within its noise floor; taken as a direction, it made the -z rise an unloading motion.
@example(
    velocity=-0.083,
    force=-0.00045,
    held=0.0025,
    limit=0.0046,
    f_spring=0.00095,
    spring_speed=0.0099,
    noise_floor=0.00047,
)
def test_a_held_reading_only_slows_or_stops_the_tip(
    velocity, force, held, limit, f_spring, spring_speed, noise_floor
) -> None:
    with_held = limit_axis_reference(velocity, force, held, limit, f_spring, spring_speed, noise_floor)
    without = limit_axis_reference(velocity, force, 0.0, limit, f_spring, spring_speed, noise_floor)
    low, high = sorted((0.0, without))
    assert low <= with_held <= high  # between a hold and what the estimate alone allows
    bound = _load(without, force, noise_floor)  # so it never loads faster, as the estimate says
    assert _load(with_held, force, noise_floor) <= bound + 1e-12 * abs(bound) + 1e-300
