"""Sensing on the simulated robots: Hunt-Crossley contact read exactly, taring, determinism."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from sims.contact import HuntCrossleyParams, SlabContact
from sims.robots import STEADY_HAND_HOME, make_arm, make_steady_hand
from sims.sensor import AxisParams, SensorModel, SensorParams
from sims.slave import SlaveSide
from sims.world import World, WorldParams

QUIET = SensorParams.isotropic(noise=0.0)


def slave_on_slab(depth: float, seed: int = 0, params: SensorParams = QUIET) -> SlaveSide:
    world = World()
    robot = make_steady_hand(world)
    tip = robot.tip_point()
    slab = SlabContact(tip + np.array([0.0, 0.0, depth]), [0.0, 0.0, 1.0], HuntCrossleyParams())
    return SlaveSide(world, robot, slab, SensorModel(params, seed, 1e-3), SensorModel(params, seed + 1, 1e-3))


@pytest.mark.parametrize("depth", [0.0002, 0.0005, 0.001])
def test_static_press_reads_the_hunt_crossley_force(depth: float) -> None:
    side = slave_on_slab(depth)
    for _ in range(1500):
        side.step()
    slab = side.tissue
    expected = slab.params.force(slab.depth, 0.0)  # at rest: no damping term
    assert expected > 0.0
    # The tip pushes the tissue down with the Hunt-Crossley force: F_t = (0, 0, -F).
    assert abs(side.tip_force_sensed[2] + expected) < 0.05e-3
    assert np.all(np.abs(side.tip_force_sensed[:2]) < 0.05e-3)
    np.testing.assert_allclose(side.tissue_force, side.tip_wrench[:3], atol=0.05e-3)


def test_free_moving_tool_reads_zero_after_taring() -> None:
    with World() as world:
        robot = make_arm(world)
        home = robot.measured_jp()
        worst = 0.0
        for tick in range(2000):
            t = tick * 1e-3
            robot.servo_jp(home + 0.05 * np.sin(2 * np.pi * 0.5 * t) * np.array([1, 1, 0, 1, 0, 1, 1.0]))
            world.step()
            if tick > 200:
                worst = max(worst, float(np.linalg.norm(robot.measured_cf()[:3])))
        # Untared, the 0.1 g tip alone would read 0.98 mN.
        assert worst < 0.05e-3


def test_handle_sensor_reads_the_operator_wrench() -> None:
    with World() as world:
        robot = make_steady_hand(world)
        applied = np.array([0.8, -0.3, -0.5, 0.01, -0.02, 0.005])
        for _ in range(500):
            robot.apply_handle_wrench(applied)
            world.step()
        np.testing.assert_allclose(robot.handle_cf(), applied, atol=1e-4)


def test_tip_after_the_prismatic_stages_gets_rigid_contact_force() -> None:
    # docs/references.md, "PyBullet": a tip welded straight after a prismatic-only chain got no contact force;
    # our rotary joints sit between the stages and the tool.
    with World() as world:
        robot = make_steady_hand(world)
        tip = robot.tip_point()
        client = world.client
        box = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.01, 0.01, 0.005])
        bead = robot.tool.shaft_diameter / 2  # the tip bead sits 0.1 mm above the box
        client.createMultiBody(0.0, box, basePosition=[tip[0], tip[1], tip[2] - bead - 0.0001 - 0.005])
        target = STEADY_HAND_HOME.copy()
        for tick in range(1000):
            target[2] = -min(tick, 500) * 1e-6  # press 0.5 mm down into the rigid box
            robot.servo_jp(target)
            world.step()
        assert robot.measured_cf()[2] < -0.01  # pushing down on the box, well over 10 mN


def run_session(
    seed: int, steps: int = 2000, params: SensorParams | None = None
) -> tuple[np.ndarray, np.ndarray]:
    drifting = AxisParams(bias_drift=0.001)
    params = params or SensorParams(drifting, drifting, dropout_probability=0.01, spike_probability=0.01)
    side = slave_on_slab(0.0003, seed=seed, params=params)
    home = side.robot.measured_jp()
    joints, readings = [], []
    for tick in range(steps):
        target = home.copy()
        target[0] = 0.002 * np.sin(tick * 2e-3)
        target[4] = 0.05 * np.sin(tick * 3e-3)
        side.robot.servo_jp(target)
        side.step()
        joints.append(np.concatenate((side.robot.measured_jp(), side.robot.measured_jv())))
        readings.append(np.concatenate((side.tip_force_sensed, side.handle_force_sensed)))
    return np.array(joints), np.array(readings)


def test_same_seed_gives_identical_states_and_readings() -> None:
    joints_a, readings_a = run_session(seed=7)
    joints_b, readings_b = run_session(seed=7)
    np.testing.assert_array_equal(joints_a, joints_b)
    np.testing.assert_array_equal(readings_a, readings_b)  # NaN dropouts in the same places
    assert np.isnan(readings_a).any()
    joints_c, readings_c = run_session(seed=8)
    np.testing.assert_array_equal(joints_a, joints_c)  # the physics never sees the noise
    assert not np.array_equal(np.nan_to_num(readings_a), np.nan_to_num(readings_c))


def test_sensor_model_corruptions() -> None:
    exact = np.array([0.001, -0.002, 0.003])
    quantized = SensorModel(SensorParams.isotropic(noise=0.0, quantization=0.0005), 0, 1e-3).read(exact)
    np.testing.assert_allclose(quantized, [0.001, -0.002, 0.003], atol=1e-15)
    noisy = SensorModel(SensorParams.isotropic(noise=0.00025), 0, 1e-3)
    samples = np.array([noisy.read(exact) for _ in range(20000)])
    np.testing.assert_allclose(samples.std(axis=0), 0.00025, rtol=0.03)
    np.testing.assert_allclose(samples.mean(axis=0), exact, atol=0.00001)
    quiet = AxisParams(noise=0.0)
    spiky = SensorModel(SensorParams(quiet, quiet, spike_probability=0.1, spike_magnitude=0.01), 0, 1e-3)
    spikes = np.array([spiky.read(exact) for _ in range(5000)])
    assert spiky.spikes == int(np.sum(np.any(np.abs(spikes - exact) > 0.005, axis=1)))
    assert 350 < spiky.spikes < 650
    drifting = SensorModel(SensorParams.isotropic(noise=0.0, bias_drift=0.001), 0, 1e-3)
    for _ in range(10000):
        drifting.read(exact)
    assert 0 < np.linalg.norm(drifting.bias) < 0.01  # a random walk of 0.001 N/sqrt(s) for 10 s


def test_interpolated_setpoints_move_the_tool_without_stop_and_go_forces() -> None:
    # A 1 kHz setpoint stream on 2 kHz physics: jumping then holding makes the tool accelerate
    # and stop every cycle, which the tip sensor reads as force; interpolating does not.
    worst = {}
    for mode in ("interpolate", "hold"):
        with World(WorldParams(timestep=0.0005)) as world:
            robot = make_steady_hand(world)
            for _ in range(200):
                robot.advance_servo()
                world.step()
            q = robot.measured_jp()
            worst[mode] = 0.0
            for cycle in range(300):
                q = q.copy()
                q[0] += 3e-3 * 1e-3  # the x stage at 3 mm/s
                if mode == "interpolate":
                    robot.interpolate_jp(q, 2)
                else:
                    robot.servo_jp(q)
                for _ in range(2):
                    robot.advance_servo()
                    world.step()
                    if cycle > 100:
                        worst[mode] = max(worst[mode], float(np.linalg.norm(robot.measured_cf()[:3])))
            assert robot.measured_jp()[0] == pytest.approx(q[0], abs=1e-9)  # both arrive
    assert worst["interpolate"] < 1e-5  # N: under 0.01 mN
    assert worst["hold"] > 5e-4  # the control: stop-and-go reads as 0.5 mN and more
