"""The hand's tremor and drift (sims/hand_noise.py) against their closed forms, and each block
kernel against its readable reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from sims.hand_noise import (
    BLOCK,
    Drift,
    HandNoise,
    Tremor,
    drift_reference,
    hand_noise_reference,
    noise_power,
    tremor_filter,
    tremor_reference,
)

DT = 1e-3


def draw(source, count: int) -> np.ndarray:
    return np.array([source.next() for _ in range(count)])


def test_the_noise_power_is_the_impulse_response_energy() -> None:
    # Parseval: the variance of unit white noise through H is sum h[n]^2 (the response has
    # decayed to nothing in 20 s at a 4 Hz bandwidth).
    sos = tremor_filter(DT)
    impulse = np.zeros(20000)
    impulse[0] = 1.0
    energy = float(np.sum(signal.sosfilt(sos, impulse) ** 2))
    assert noise_power(sos) == pytest.approx(energy, rel=1e-6)


def test_tremor_has_its_rms_and_lies_in_8_to_12_hz() -> None:
    rms = 1e-4
    tremor = draw(Tremor(rms, DT, np.random.default_rng(5)), 60000)  # 60 s, 3 axes
    # 60 s of a 4 Hz-wide process: about 2 B T = 480 independent samples per axis, 1440 in
    # all: the RMS estimate's SD is about 2 %.
    assert np.sqrt(np.mean(tremor**2)) == pytest.approx(rms, rel=0.08)
    frequencies, power = signal.welch(tremor, fs=1.0 / DT, nperseg=8192, axis=0)
    band = (frequencies >= 8.0) & (frequencies <= 12.0)
    assert power[band].sum() / power.sum() > 0.9


def test_tremor_blocks_agree_with_one_pass_filtering() -> None:
    count = 3 * BLOCK + 17
    fast = draw(Tremor(1e-4, DT, np.random.default_rng(11)), count)
    reference = tremor_reference(1e-4, DT, np.random.default_rng(11), count)
    np.testing.assert_allclose(fast, reference, rtol=0, atol=1e-18)


@pytest.mark.parametrize("tau", [0.02, 0.2])
def test_drift_has_the_stationary_variance_and_autocorrelation_of_its_closed_form(tau: float) -> None:
    sigma, count = 5e-4, 400_000  # 400 s: T / (2 tau) >= 1000 independent samples per axis
    x = draw(Drift(sigma, tau, DT, np.random.default_rng(2)), count)
    assert np.var(x) == pytest.approx(sigma**2, rel=0.1)
    for lag_s in (DT, tau, 2 * tau):
        lag = round(lag_s / DT)
        correlation = np.mean(x[:-lag] * x[lag:]) / np.mean(x * x)
        assert correlation == pytest.approx(math.exp(-lag * DT / tau), abs=0.04)
    # the exact discretization: the one-step regression coefficient is exp(-dt / tau)
    one_step = np.sum(x[:-1] * x[1:]) / np.sum(x[:-1] ** 2)
    assert one_step == pytest.approx(
        math.exp(-DT / tau), abs=3 * math.sqrt((1 - math.exp(-2 * DT / tau)) / count)
    )


def test_drift_starts_stationary() -> None:
    # x[0] ~ N(0, sigma^2): over many seeds, the first samples have the stationary variance.
    sigma = 5e-4
    first = np.array([Drift(sigma, 1.0, DT, np.random.default_rng(seed)).next() for seed in range(3000)])
    assert np.var(first) == pytest.approx(sigma**2, rel=0.1)


def test_drift_blocks_agree_with_the_recursion_written_out() -> None:
    count = 2 * BLOCK + 300
    fast = draw(Drift(5e-4, 0.5, DT, np.random.default_rng(4)), count)
    reference = drift_reference(5e-4, 0.5, DT, np.random.default_rng(4), count)
    np.testing.assert_allclose(fast, reference, rtol=1e-12, atol=1e-18)


def test_the_default_drift_lies_below_2_hz() -> None:
    # An OU process's spectrum is Lorentzian: the share below f is (2 / pi) atan(2 pi f tau).
    tau = 1.0
    x = draw(Drift(5e-4, tau, DT, np.random.default_rng(8)), 200_000)
    frequencies, power = signal.welch(x, fs=1.0 / DT, nperseg=1 << 15, axis=0)
    share = power[frequencies <= 2.0].sum() / power.sum()
    assert share == pytest.approx(2 / math.pi * math.atan(2 * math.pi * 2.0 * tau), abs=0.02)
    assert share > 0.9


def test_zero_amplitudes_are_still() -> None:
    assert not draw(Tremor(0.0, DT, np.random.default_rng(0)), 10).any()
    assert not draw(Drift(0.0, 1.0, DT, np.random.default_rng(0)), 10).any()


def test_a_generator_draws_the_same_normals_in_blocks_as_at_once() -> None:
    # the noise's blocks rest on it: BLOCK rows twice are the first and second halves of 2 BLOCK
    at_once = np.random.default_rng(9).standard_normal((2 * BLOCK, 3))
    rng = np.random.default_rng(9)
    blocks = np.vstack((rng.standard_normal((BLOCK, 3)), rng.standard_normal((BLOCK, 3))))
    assert blocks.tobytes() == at_once.tobytes()


@pytest.mark.parametrize("rms, sigma", [(1e-4, 5e-4), (2e-5, 5e-4), (0.0, 5e-4), (1e-4, 0.0), (0.0, 0.0)])
def test_the_noise_blocks_are_bit_for_bit_the_ticks_of_tremor_and_drift(rms: float, sigma: float) -> None:
    def sources() -> tuple[Tremor, Drift]:
        return Tremor(rms, DT, np.random.default_rng(1)), Drift(sigma, 0.5, DT, np.random.default_rng(2))

    count = 3 * BLOCK + 5
    tremor, drift = sources()
    blocks = np.vstack([tremor.block() for _ in range(4)]), np.vstack([drift.block() for _ in range(4)])
    tremor, drift = sources()
    ticks = draw(tremor, 4 * BLOCK), draw(drift, 4 * BLOCK)
    assert blocks[0].tobytes() == ticks[0].tobytes() and blocks[1].tobytes() == ticks[1].tobytes()
    fast = draw(HandNoise(*sources(), DT), count)
    reference = hand_noise_reference(*sources(), DT, count)
    assert fast.tobytes() == reference.tobytes()
    assert fast[0, 3:].tolist() == [0.0, 0.0, 0.0]  # no rate before the first tick


def test_any_block_size_gives_the_same_bits(monkeypatch: pytest.MonkeyPatch) -> None:
    # the filters' state is carried and the generator's stream is one: BLOCK is a speed choice
    import sims.hand_noise as hand_noise

    def ticks() -> np.ndarray:
        tremor = Tremor(1e-4, DT, np.random.default_rng(3))
        drift = Drift(5e-4, 0.5, DT, np.random.default_rng(4))
        return draw(HandNoise(tremor, drift, DT), 2 * BLOCK + 7)

    at_shipped = ticks()
    monkeypatch.setattr(hand_noise, "BLOCK", 1000)
    assert ticks().tobytes() == at_shipped.tobytes()
