"""What "measurable" means for a tool-frame tip sensor (teleop/admission.py, docs/sensing.md):
the limit against the noise of the estimate it acts on, for a force along the noisiest axis;
the filter's noise gain from its design, against a simulation; the filters designed for the
noise they get."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import session_variant

from scaling.config import DEFAULT_SESSION_NOISE
from scaling.force_filter import FilterParams, TipForceFilter, design_force_filter, noise_gain
from sims.sensor import TIP_AXIAL, TIP_SENSOR
from teleop.admission import NOISE_SIGMAS, estimate_noise
from teleop.session import SessionConfigError, load_session


@pytest.mark.parametrize(
    "params", [FilterParams(), FilterParams(measurement_noise=0.002, process_noise=0.01)]
)
def test_the_noise_gain_is_the_filters_impulse_response_energy(params: FilterParams) -> None:
    # sqrt(sum h_k^2) of the impulse response of the steady-state loop, summed directly.
    design = design_force_filter(params)
    k_force, k_rate = design.gain
    dt = 1.0 / params.rate_hz
    force, rate, energy = 0.0, 0.0, 0.0
    for k in range(20_000):
        predicted = force + dt * rate
        innovation = (1.0 if k == 0 else 0.0) - predicted
        force, rate = predicted + k_force * innovation, rate + k_rate * innovation
        energy += force * force
    assert noise_gain(design) == pytest.approx(math.sqrt(energy), rel=1e-9)


def test_the_noise_gain_is_what_a_simulated_noisy_sensor_gets_through_the_filter() -> None:
    # White noise of 2 mN through the limit's filter (designed for it): the estimate's SD. The
    # estimate is correlated over a few readings (a 2.5 ms time constant), so 200,000 readings
    # give about 1 % of standard error on the SD; 4 % is over 4 of them.
    params = FilterParams(measurement_noise=0.002)
    filter_ = TipForceFilter(params, guard=False)
    noise = np.random.default_rng(5).standard_normal((200_000, 3)) * 0.002
    estimates = np.array([list(filter_.step(row)) for row in noise.tolist()])[1000:]
    expected = noise_gain(filter_.design) * 0.002
    np.testing.assert_allclose(estimates.std(axis=0), expected, rtol=0.04)
    assert filter_.outliers == 0  # a filter designed for the sensor's noise gates nothing out


def test_a_filter_designed_for_less_noise_than_the_axial_gates_honest_readings_out() -> None:
    # The reason the filters are designed for the noisiest axis: at 6 innovation SDs of a
    # 0.25 mN design (1.93 mN), a third of 2 mN readings are rejected.
    filter_ = TipForceFilter(FilterParams(measurement_noise=0.00025), guard=False)
    noise = np.random.default_rng(6).standard_normal((5000, 3)) * TIP_AXIAL.noise
    for row in noise.tolist():
        filter_.step(row)
    assert filter_.outliers > 0.2 * noise.size


def test_a_session_designs_its_filters_for_the_tip_sensors_noisiest_axis() -> None:
    config = load_session(Path(__file__).resolve().parents[1] / "configs/sessions/membrane_peel.yaml")
    assert config.sim.tip_sensor == TIP_SENSOR
    assert config.scaling.filter.measurement_noise == TIP_AXIAL.noise == DEFAULT_SESSION_NOISE
    assert config.scaling.feedback_filter.measurement_noise == TIP_AXIAL.noise
    # The peel's limit: 4 SDs of the estimate (the noise gain times 2 mN), under its 7 mN.
    sigma = noise_gain(design_force_filter(config.scaling.filter)) * TIP_AXIAL.noise
    assert estimate_noise(config) == pytest.approx(sigma, rel=1e-12)
    assert NOISE_SIGMAS * sigma < config.scaling.limit.f_max


@pytest.mark.parametrize(
    "sensor",
    [
        {"axial": {"noise": 0.008}},  # along the shaft
        {"transverse": {"noise": 0.008}},  # across it: the force may act along either
    ],
    ids=["axial", "transverse"],
)
def test_a_limit_under_4_sds_of_the_estimate_on_the_noisiest_axis_is_refused(tmp_path: Path, sensor) -> None:
    path = session_variant(tmp_path, "membrane_peel", {"sim.tip_sensor": sensor})
    with pytest.raises(SessionConfigError) as refused:
        load_session(path)
    error = refused.value
    assert error.key == "scaling.limit.f_max" and "noisiest axis" in str(error)
    gain = noise_gain(design_force_filter(FilterParams(measurement_noise=0.008)))
    floor = NOISE_SIGMAS * gain * 0.008
    assert floor > 0.007  # the hand computation: 4 x gain x 8 mN is over the 7 mN limit
    assert f"at least {floor:.3g} N" in str(error)


def test_a_filter_designed_for_less_than_the_sensors_noise_is_refused(tmp_path: Path) -> None:
    path = session_variant(tmp_path, "membrane_peel", {"scaling.filter": {"measurement_noise": 0.00025}})
    with pytest.raises(SessionConfigError) as refused:
        load_session(path)
    assert refused.value.key == "scaling.filter.measurement_noise"
    assert "at least 0.002 N" in str(refused.value) and "noisiest tool axis" in str(refused.value)


def test_a_limit_the_smallest_range_cannot_see_is_refused(tmp_path: Path) -> None:
    # 7 mN x 1.1 = 7.7 mN: an axial range of 7.5 mN saturates below it.
    path = session_variant(tmp_path, "membrane_peel", {"sim.tip_sensor": {"axial": {"range": 0.0075}}})
    with pytest.raises(SessionConfigError) as refused:
        load_session(path)
    assert refused.value.key == "scaling.limit.f_max" and "smallest-range axis" in str(refused.value)


@pytest.mark.parametrize("axis", ["transverse", "axial"])
def test_a_resolution_coarser_than_two_noise_sds_is_refused_under_a_limit(tmp_path: Path, axis: str) -> None:
    # 12 mN steps on a noiseless axis against a 7 mN limit: the error of a still force is
    # deterministic, up to 6 mN, and no filter averages it (found in review).
    sensor = {axis: {"noise": 0.0, "quantization": 0.012}}
    path = session_variant(tmp_path, "membrane_peel", {"sim.tip_sensor": sensor})
    with pytest.raises(SessionConfigError) as error:
        load_session(path)
    assert error.value.key == f"sim.tip_sensor.{axis}.quantization"
    assert "at most 2 noise SDs" in error.value.expected
    # Twice the noise SD is still a noise the filter averages: admitted.
    fine = {axis: {"noise": 0.002, "quantization": 0.004}}
    load_session(session_variant(tmp_path, "membrane_peel", {"sim.tip_sensor": fine}, "fine"))


def test_a_filter_design_that_cannot_converge_is_refused_at_its_key(tmp_path: Path) -> None:
    """A tip sensor 250,000 N noisy (found by the config fuzzer): the filters, designed for it,
    would need about 2e6 covariance steps; refused at the filter's key, not a ScalingError from
    inside the loader."""
    path = session_variant(tmp_path, "membrane_peel", {"sim.tip_sensor.transverse.noise": 250000.0})
    with pytest.raises(SessionConfigError) as refused:
        load_session(path)
    assert refused.value.key == "scaling.filter.process_noise"
    assert "would need about 2.03e+06 steps" in str(refused.value)
