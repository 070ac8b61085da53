"""Tip-force filter: equals filterpy after convergence, reduces noise, gates outliers, holds on NaN."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from scaling import FilterParams, ScalingError, TipForceFilter, design_force_filter
from scaling.force_filter import FEEDBACK_FILTER, make_kalman_filter
from scaling.limiting import LimitParams, TipForceLimiter

NOISE = 0.00025
TIME = np.arange(0.0, 3.0, 1e-3)


def run(filter_: TipForceFilter, readings: np.ndarray) -> np.ndarray:
    return np.array([list(filter_.step(reading)) for reading in readings])


def test_fixed_gain_form_matches_filterpy_after_convergence() -> None:
    params = FilterParams(gate_sigma=1e6)
    rng = np.random.default_rng(1)
    signal = 0.004 * np.sin(2 * np.pi * 1.5 * TIME) + rng.normal(0.0, NOISE, TIME.size)
    kf = make_kalman_filter(params)
    kf.x = np.array([[signal[0]], [0.0]])
    reference = []
    for z in signal[1:]:
        kf.predict()
        kf.update(np.array([[z]]))
        reference.append(kf.x[0, 0])
    ours = TipForceFilter(params)
    ours.step(np.full(3, signal[0]))
    estimates = run(ours, np.repeat(signal[1:, None], 3, axis=1))[:, 0]
    np.testing.assert_allclose(estimates[1000:], np.array(reference)[1000:], rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "truth", [0.005 * TIME, 0.005 * np.sin(2 * np.pi * 2.0 * TIME)], ids=["ramp 5 mN/s", "sine 2 Hz 5 mN"]
)
@pytest.mark.parametrize("params", [FilterParams(), FEEDBACK_FILTER], ids=["limit's", "feedback's"])
def test_rms_error_is_the_designed_estimate_sigma(truth: np.ndarray, params: FilterParams) -> None:
    rng = np.random.default_rng(2)
    readings = truth[:, None] + rng.normal(0.0, NOISE, (truth.size, 3))
    estimates = run(TipForceFilter(params), readings)
    settled = slice(500, None)
    raw_rms = np.sqrt(np.mean((readings[settled] - truth[settled, None]) ** 2))
    filtered_rms = np.sqrt(np.mean((estimates[settled] - truth[settled, None]) ** 2))
    # The converged filter's sqrt(P) (the limit's: 0.157 mN, the feedback's: 0.096 mN, against
    # the sensor's 0.25 mN); a 2 Hz sine bends more than the model expects: up to 20 % more.
    sigma = design_force_filter(params).estimate_sigma
    assert 0.85 * sigma < filtered_rms < 1.2 * sigma
    assert filtered_rms < 0.65 * raw_rms


def test_spikes_are_rejected_and_counted() -> None:
    rng = np.random.default_rng(3)
    truth = 0.003 + 0.001 * TIME
    readings = truth[:, None] + rng.normal(0.0, NOISE, (TIME.size, 3))
    spikes = np.arange(600, 2900, 250)
    readings[spikes, 1] += 0.02  # 80 sigma on one axis
    filter_ = TipForceFilter(FilterParams())
    estimates = run(filter_, readings)
    assert filter_.outliers == len(spikes)
    assert np.max(np.abs(estimates[500:, 1] - truth[500:])) < 6 * NOISE
    assert filter_.step_restarts == 0


def test_a_real_step_is_accepted_after_max_rejections() -> None:
    params = FilterParams(max_rejections=5)
    filter_ = TipForceFilter(params)
    for _ in range(200):
        filter_.step(np.zeros(3))
    for tick in range(10):
        estimate = list(filter_.step(np.array([0.0, 0.0, 0.005])))
        if tick < 4:
            assert estimate[2] == pytest.approx(0.0, abs=1e-12)
    assert filter_.step_restarts == 1
    assert estimate[2] == pytest.approx(0.005, abs=1e-4)


def test_the_estimate_restarts_after_a_dead_sensor() -> None:
    # A 500 ms outage: extrapolating the rate over it left a phantom of 15 mN (SD) that the
    # limit backed off from; after a fault the first reading back restarts the estimate.
    rng = np.random.default_rng(5)
    filter_ = TipForceFilter(FilterParams(max_misses=10))
    for _ in range(500):
        filter_.step(np.array([0.0, 0.0, 0.005]) + rng.normal(0.0, NOISE, 3))
    filter_.rate[2] = 0.05  # a 50 mN/s rate estimate when the sensor dies
    for _ in range(500):
        filter_.step(None)
    assert filter_.sensor_fault
    filter_.step(np.array([0.0, 0.0, 0.005]))
    assert not filter_.sensor_fault
    assert filter_.force[2] == pytest.approx(0.005) and filter_.rate[2] == 0.0
    assert filter_.held == [0.0, 0.0, 0.0]


def test_missing_readings_hold_the_prediction_and_raise_a_fault() -> None:
    params = FilterParams(max_misses=4)
    filter_ = TipForceFilter(params)
    for t in TIME[:300]:
        filter_.step(np.full(3, 0.01 * t))  # a 10 mN/s ramp
    before = list(filter_.force)
    rate = list(filter_.rate)
    held = list(filter_.step(np.array([np.nan, 0.0, 0.0])))
    np.testing.assert_allclose(held, np.array(before) + 1e-3 * np.array(rate), atol=1e-15)
    assert not filter_.sensor_fault
    for _ in range(2):
        filter_.step(None)
    assert not filter_.sensor_fault and filter_.consecutive_misses == 3
    filter_.step(None)
    assert filter_.sensor_fault
    filter_.step(np.full(3, 0.003))
    assert not filter_.sensor_fault and filter_.consecutive_misses == 0


def test_design_converges_and_params_are_validated() -> None:
    design = design_force_filter(FilterParams())
    assert 0.0 < design.gain[0] < 1.0 and design.gain[1] > 0.0
    assert design.innovation_sigma > NOISE
    with pytest.raises(ScalingError, match="max_misses"):
        FilterParams(max_misses=0)
    with pytest.raises(ScalingError, match="measurement_noise"):
        FilterParams(measurement_noise=-1.0)


@pytest.mark.parametrize("seed", range(20))
def test_the_guard_sees_a_fast_rise_the_gate_rejects(seed: int) -> None:
    rng = np.random.default_rng(seed)
    filter_ = TipForceFilter(FilterParams(max_rejections=10))  # no restart within this test
    for _ in range(200):  # free space: the estimate dithers about zero, either side of it
        filter_.step(rng.normal(0.0, NOISE, 3))
    # The force jumps by 4 mN in a tick and keeps rising: the gate rejects it, the hold does not.
    rising = [0.004 + 0.0005 * k for k in range(4)]
    for value in rising:
        before = filter_.force[2]
        filter_.step(np.array([0.0, 0.0, value]))
        assert abs(filter_.force[2] - before) < 1e-4  # held by the gate (the rate's drift only)
        assert filter_.held[2] == pytest.approx(value)  # seen by the limit at once
    filter_.step(None)  # a missing reading does not lower what is held
    assert filter_.held[2] == pytest.approx(rising[-1])
    filter_.step(np.array([0.0, 0.0, -0.003]))  # nor does a smaller rejected reading
    assert filter_.held[2] == pytest.approx(rising[-1])
    filter_.step(np.array([0.0, 0.0, -0.008]))  # a larger one of either sign is held
    assert filter_.held[2] == pytest.approx(-0.008)


def test_a_spike_lifts_the_hold_for_its_window_only() -> None:
    params = FilterParams(max_rejections=5)
    filter_ = TipForceFilter(params)
    for _ in range(200):
        filter_.step(np.array([0.0, 0.0, 0.002]))
    filter_.step(np.array([0.0, 0.0, 0.009]))  # one 7 mN spike
    assert filter_.held[2] == pytest.approx(0.009)
    held = [filter_.step(np.array([0.0, 0.0, 0.002])) and filter_.held[2] for _ in range(8)]
    window = params.max_rejections + 1
    assert all(h == pytest.approx(0.009) for h in held[: window - 1])  # held for the window
    assert all(h == 0.0 for h in held[window - 1 :])  # then nothing
    assert filter_.force[2] == pytest.approx(0.002, abs=1e-5)  # the estimate never took it
    assert filter_.held[:2] == [0.0, 0.0]  # the other axes were never rejected


def test_a_spike_against_a_rise_does_not_blind_the_limit() -> None:
    # The soak's case (seed 13, session 771): the tip enters the tissue at 0.1 m/s (-z), the
    # true force rising 1.2 mN a tick; a +2.5 mN spike comes while the estimate is still within
    # its noise floor. Held as a signed force it made the descent an unloading motion, and the
    # limiter let it through for the window: 7.95 mN against a 4.76 mN limit. Whatever is held,
    # the limited descent stays within the spring's envelope of the margin the rise leaves.
    params = LimitParams(f_max=0.0046, f_spring=0.00095)
    filter_ = TipForceFilter(FilterParams())
    limiter = TipForceLimiter(params, spring_speed=0.0099, noise_floor=filter_.noise_floor)
    for _ in range(200):
        filter_.step(np.zeros(3))
    readings = [-0.0002, -0.0007, 0.0025, -0.0011, -0.0019, -0.0035, -0.0049, math.nan, -0.0075]
    for z in readings:
        filter_.step(np.array([0.0, 0.0, z]))
        vz = limiter.limit((0.0, 0.0, -0.1), filter_.force, (0.0, 0.0, -0.1), filter_.held)[2]
        size = max(abs(filter_.force[2]), abs(filter_.held[2]))
        envelope = 0.0099 * max(limiter.limits[2] - size, 0.0) / 0.00095
        assert -vz <= envelope * (1 + 1e-12)
    assert vz >= 0.0  # past the limit: backing off (or held)


def test_a_rejected_reading_leaves_the_window_after_its_own_readings() -> None:
    # A 10 mN reading rejected, then a 3 mN one 4 readings later: the window (6 readings) ends
    # for the first after 6 readings even though the second is still in it (review: the larger,
    # older one was kept for as long as rejections kept coming).
    filter_ = TipForceFilter(FilterParams(max_rejections=5))
    for _ in range(200):
        filter_.step(np.zeros(3))
    sequence = [0.010, 0.0, 0.0, 0.0, 0.003, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    held = []
    for z in sequence:
        filter_.step(np.array([0.0, 0.0, z]))
        held.append(filter_.held[2])
    assert held[:6] == [0.010] * 6  # the first reading and the 5 after it
    assert held[6:10] == [0.003] * 4  # then the second alone, to its own 6th reading
    assert held[10] == 0.0


def test_both_scalers_hand_the_held_readings_to_their_limiter() -> None:
    # A 6 mN reading the gate rejects, against a 4.6 mN limit, while the estimate sits at zero:
    # the limiter must see it (a hold of the loading axis), in teleoperation and in cooperation.
    from scaling import AdmittanceParams, CooperativeScaler, FeedbackParams, TeleopScaler

    limit = LimitParams(f_max=0.0046, f_spring=0.00095)
    teleop = TeleopScaler(FeedbackParams(), FilterParams(), limit, spring_speed=0.0099)
    cooperative = CooperativeScaler(AdmittanceParams(), FilterParams(), limit, spring_speed=0.0099)
    for scaler in (teleop, cooperative):
        for _ in range(200):
            scaler.observe(np.zeros(3))
    before = teleop.command((0.0, 0.0, 0.005, 0.0, 0.0, 0.0))[2]
    pushed = cooperative.scale(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))[2]
    for scaler in (teleop, cooperative):
        scaler.observe(np.array([0.0, 0.0, 0.006]))
        assert scaler.filter.held[2] == 0.006 and abs(scaler.filter.force[2]) < 1e-4
    assert before > 0.0 and pushed > 0.0
    assert teleop.command((0.0, 0.0, 0.005, 0.0, 0.0, 0.0))[2] == 0.0
    assert cooperative.scale(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))[2] == 0.0


def test_a_design_that_cannot_converge_is_refused_before_iterating() -> None:
    """The step estimate from the Riccati solution's closed loop brackets the steps the loop
    takes (0.79-0.98 of it), so a design needing far more than the limit is refused at once,
    and one within it still converges."""
    from scaling.force_filter import _steps_needed, make_kalman_filter

    for noise in (1.0, 0.01, 1e-6, 1e-10):
        params = dataclasses.replace(FilterParams(), process_noise=noise)
        taken = design_force_filter(params).iterations
        estimate = _steps_needed(make_kalman_filter(params))
        assert 0.75 * estimate <= taken <= estimate, (noise, taken, estimate)
    slow = dataclasses.replace(FilterParams(), process_noise=1e-10)  # about 16,000 steps
    with pytest.raises(ScalingError, match=r"would need about 2\.03e\+04 steps .*at most 5000"):
        design_force_filter(slow, max_iterations=5000)
    # within the limit it iterates as before: 16,257 steps of 17,000 allowed
    assert design_force_filter(slow, max_iterations=17_000).iterations == design_force_filter(slow).iterations
