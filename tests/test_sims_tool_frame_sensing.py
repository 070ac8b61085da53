"""The tip sensor reads in the tool frame (sims/sensor.py, docs/sensing.md): each axis' noise,
drift, quantization and range are its own, the reading goes back to the world frame through the
tool's rotation, and the float kernel agrees with its numpy reference."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

from core.so3 import Rows
from sims.robots import STEADY_HAND_HOME, make_steady_hand
from sims.sensor import (
    HANDLE_SENSOR,
    TIP_SENSOR,
    AxisParams,
    SensorModel,
    SensorParams,
    sensor_reading_reference,
)
from sims.world import World

DT = 1e-3
P = 1e-6  # the chance a chi-square bound below fails on a correct model (two-sided)


def rows_of(matrix: np.ndarray) -> Rows:
    return tuple(tuple(float(v) for v in row) for row in matrix)  # type: ignore[return-value]


def variance_bounds(sigma: float, samples: int, dof: int | None = None) -> tuple[float, float]:
    """The interval holding a sample variance of `samples` normal values of SD sigma with
    probability 1 - P: sigma^2 chi2_{dof} / dof at its P/2 and 1 - P/2 quantiles."""
    dof = samples - 1 if dof is None else dof
    return sigma**2 * chi2.ppf(P / 2, dof) / dof, sigma**2 * chi2.ppf(1 - P / 2, dof) / dof


def readings_along(
    params: SensorParams, rotation: np.ndarray, direction_in_tool: np.ndarray, n: int
) -> np.ndarray:
    """n readings of a 5 mN force along `direction_in_tool`, each projected on that direction
    in the world (the reading's component along the force)."""
    along = rotation @ direction_in_tool
    exact = 0.005 * along
    sensor = SensorModel(params, 11, DT)
    rows = rows_of(rotation)
    return np.array([sensor.read(exact.tolist(), rows) for _ in range(n)]) @ along


def test_a_force_along_the_shaft_gets_the_axial_noise_and_across_it_the_transverse() -> None:
    rotation = Rotation.from_rotvec([0.4, -1.1, 0.7]).as_matrix()  # a tool pose off every world axis
    n = 20_000
    axial = readings_along(TIP_SENSOR, rotation, np.array([0.0, 0.0, 1.0]), n)
    across = readings_along(TIP_SENSOR, rotation, np.array([0.6, 0.8, 0.0]), n)
    for values, sigma in ((axial, TIP_SENSOR.axial.noise), (across, TIP_SENSOR.transverse.noise)):
        low, high = variance_bounds(sigma, n)
        assert low <= values.var(ddof=1) <= high
        # The mean is the exact 5 mN, within 5 standard errors.
        assert abs(values.mean() - 0.005) <= 5 * sigma / math.sqrt(n)


def test_the_readings_covariance_in_the_world_is_the_rotated_tool_covariance() -> None:
    # Sigma_world = R diag(t^2, t^2, a^2) R^T: each entry within 6 of its standard errors.
    rotation = Rotation.from_rotvec([0.0, 0.5, 0.0]).as_matrix()  # the steady hand's tilt range
    sensor, n = SensorModel(TIP_SENSOR, 3, DT), 40_000
    rows = rows_of(rotation)
    samples = np.array([sensor.read((0.0, 0.0, 0.0), rows) for _ in range(n)])
    t, a = TIP_SENSOR.transverse.noise, TIP_SENSOR.axial.noise
    expected = rotation @ np.diag([t * t, t * t, a * a]) @ rotation.T
    measured = np.cov(samples.T)
    # Var of a sample covariance of jointly normal x, y: (s_xy^2 + s_xx s_yy) / n.
    error = np.sqrt((expected**2 + np.outer(np.diag(expected), np.diag(expected))) / n)
    assert np.all(np.abs(measured - expected) <= 6 * error)


def test_each_axis_saturates_at_its_own_range_and_flags_it() -> None:
    quiet = SensorParams(AxisParams(noise=0.0, range=0.02), AxisParams(noise=0.0, range=0.01))
    rotation = Rotation.from_rotvec([0.3, 0.2, -0.9]).as_matrix()
    rows = rows_of(rotation)
    sensor = SensorModel(quiet, 0, DT)
    # 15 mN across the shaft: within the 20 mN transverse range, read exactly, not flagged.
    across = rotation @ np.array([0.015, 0.0, 0.0])
    np.testing.assert_allclose(sensor.read(across.tolist(), rows), across, atol=1e-17)
    assert sensor.saturations == 0 and not sensor.take_clipped()
    # 15 mN along it and 3 mN across: the axial part clipped at 10 mN, the rest untouched.
    both = rotation @ np.array([0.003, 0.0, 0.015])
    reading = np.array(sensor.read(both.tolist(), rows))
    np.testing.assert_allclose(rotation.T @ reading, [0.003, 0.0, 0.01], atol=1e-17)
    assert sensor.saturations == 1 and sensor.take_clipped() and not sensor.take_clipped()
    # 25 mN across: clipped at 20 mN on that axis.
    far = np.array(sensor.read((rotation @ np.array([0.0, -0.025, 0.0])).tolist(), rows))
    np.testing.assert_allclose(rotation.T @ far, [0.0, -0.02, 0.0], atol=1e-17)
    assert sensor.saturations == 2


def test_the_drift_is_a_random_walk_of_variance_drift_squared_times_t() -> None:
    # Var b_i(t) = bias_drift_i^2 t on each tool axis, over 400 independent sensors (seeds).
    drift_t, drift_a, steps, sensors = 0.0002, 0.001, 500, 400
    params = SensorParams(
        AxisParams(noise=0.0, bias_drift=drift_t), AxisParams(noise=0.0, bias_drift=drift_a)
    )
    biases = []
    for seed in range(sensors):
        sensor = SensorModel(params, seed, DT)
        for _ in range(steps):
            sensor.read((0.0, 0.0, 0.0))
        biases.append(sensor.bias)
    biases = np.array(biases)
    t = steps * DT
    for axis, drift in ((0, drift_t), (1, drift_t), (2, drift_a)):
        # The mean is known (0): the second moment is chi-square with `sensors` degrees of freedom.
        low, high = variance_bounds(drift * math.sqrt(t), sensors, dof=sensors)
        assert low <= np.mean(biases[:, axis] ** 2) <= high


def test_each_axis_quantizes_at_its_own_resolution() -> None:
    params = SensorParams(
        AxisParams(noise=0.0, quantization=0.0005), AxisParams(noise=0.0, quantization=0.002)
    )
    sensor = SensorModel(params, 0, DT)
    # Tool frame = world frame: 0.0013 N rounds to 0.0015 across, 0.0013 to 0.002 along; -0.0032
    # to -0.003 across, to -0.004 along.
    np.testing.assert_allclose(sensor.read((0.0013, -0.0032, 0.0013)), (0.0015, -0.003, 0.002), atol=1e-17)
    np.testing.assert_allclose(sensor.read((0.0, 0.0, -0.0032)), (0.0, 0.0, -0.004), atol=1e-17)


def test_the_steady_hands_shaft_is_the_tool_z_axis_the_sensor_reads_along() -> None:
    # Tilted, the tool's z axis (the axial one) runs from the handle's sensor point to the tip.
    with World() as world:
        q = STEADY_HAND_HOME.copy()
        q[3], q[4] = 0.2, -0.3  # roll, tilt
        robot = make_steady_hand(world, q=q)
        for _ in range(5):
            world.step()
        tip_rows, handle_rows = robot.sensor_rotations()
        shaft = robot.tip_point() - np.array(robot._handle_point)
        np.testing.assert_allclose(np.array(tip_rows)[:, 2], shaft / np.linalg.norm(shaft), atol=1e-9)
        np.testing.assert_allclose(tip_rows, handle_rows, atol=1e-12)  # one rigid tool


def test_the_handle_sensor_defaults_are_the_nano17s() -> None:
    # ATI Nano17, SI-12-0.12: 1/320 N resolution, 12 N on Fx, Fy and 17 N on Fz (docs/sensing.md).
    assert HANDLE_SENSOR.transverse.noise == HANDLE_SENSOR.axial.noise == 1 / 320
    assert (HANDLE_SENSOR.transverse.range, HANDLE_SENSOR.axial.range) == (12.0, 17.0)
    assert (TIP_SENSOR.transverse.noise, TIP_SENSOR.axial.noise, TIP_SENSOR.range) == (0.00025, 0.002, 0.02)


AXES = st.builds(
    AxisParams,
    noise=st.floats(0.0, 0.003),
    bias_drift=st.floats(0.0, 0.01),
    quantization=st.sampled_from([0.0, 0.0001, 0.0005]),
    range=st.floats(0.002, 0.03),
)


@settings(max_examples=60, deadline=None)
@given(
    transverse=AXES,
    axial=AXES,
    dropout=st.sampled_from([0.0, 0.1]),
    spikes=st.sampled_from([0.0, 0.2]),
    rotvec=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
    force=st.lists(st.floats(-0.03, 0.03), min_size=3, max_size=3),
    offset=st.lists(st.floats(-0.002, 0.002), min_size=3, max_size=3),
    seed=st.integers(0, 2**31),
)
def test_the_float_kernel_agrees_with_the_numpy_reference(
    transverse, axial, dropout, spikes, rotvec, force, offset, seed
) -> None:
    params = SensorParams(transverse, axial, dropout_probability=dropout, spike_probability=spikes)
    rotation = Rotation.from_rotvec(rotvec).as_matrix()
    sensor = SensorModel(params, seed, DT)
    sensor.offset = tuple(offset)
    draws = np.random.default_rng(seed)  # the model's own stream: 6 normals, then 4 uniforms
    normals, uniforms = draws.standard_normal((1024, 6)), draws.random((1024, 4))
    bias, clipped = np.zeros(3), 0
    exact = np.array(force)
    for k in range(50):
        fast = sensor.read(exact.tolist(), rows_of(rotation))
        reference, bias, clip = sensor_reading_reference(
            exact, rotation, params, normals[k], uniforms[k], bias, np.array(offset), DT
        )
        np.testing.assert_allclose(fast, reference, rtol=1e-12, atol=1e-15)
        clipped += clip
        exact = exact * 0.97 + 0.0005  # a force that moves
    np.testing.assert_allclose(sensor.bias, bias, rtol=1e-12, atol=1e-18)
    assert sensor.saturations == clipped
