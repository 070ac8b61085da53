"""The master side's float kernels against their array references, bit for bit: the simulated
master's step and end stop, and the 3-norm the safety layer takes (numpy's summation order).
A trace of a teleoperated session is then the same whichever form runs."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from haptics import MasterDynamics, SimulatedMaster, device_spec
from haptics.safety import _norm3

TOUCH = device_spec("Touch")


def _random_master(rng: np.random.Generator, enabled: bool) -> SimulatedMaster:
    """A master at a random state: inside or beyond its workspace (the stop acting), moving and
    turning, with a random command."""
    master = SimulatedMaster(TOUCH, MasterDynamics(), 0.001, center=rng.normal(0.0, 0.01, 3))
    if enabled:
        master.enable()
    master.position = master.center + rng.normal(0.0, TOUCH.workspace_radius, 3)
    master.velocity = rng.normal(0.0, 0.1, 3)
    master.angular_velocity = rng.normal(0.0, 1.0, 3) * rng.integers(0, 2)  # half of them still
    master.rotation = pin.exp3(rng.normal(0.0, 1.0, 3))
    master.command = rng.normal(0.0, 1.0, 6)
    return master


def _same_state(a: SimulatedMaster, b: SimulatedMaster) -> bool:
    return all(
        np.array_equal(getattr(a, name), getattr(b, name))
        for name in ("position", "velocity", "angular_velocity", "rotation")
    )


def test_master_step_is_the_array_reference_bit_for_bit() -> None:
    rng = np.random.default_rng(17)
    stopped = 0
    for trial in range(400):
        enabled = trial % 5 != 0
        fast = _random_master(rng, enabled)
        reference = SimulatedMaster(TOUCH, fast.dynamics, fast.dt, center=fast.center)
        for name in ("position", "velocity", "angular_velocity", "rotation", "command"):
            setattr(reference, name, getattr(fast, name).copy())
        reference._state = fast.operating_state
        stopped += bool(np.any(fast.stop_force_reference()))
        assert np.array_equal(fast.stop_force(), fast.stop_force_reference())
        for _ in range(3):
            hand = rng.normal(0.0, 1.0, 6)
            fast.step(hand)
            reference.step_reference(hand)
            assert _same_state(fast, reference)
    assert 50 < stopped < 350  # both sides of the workspace's stop were exercised


def test_a_still_handle_keeps_its_rotation() -> None:
    """The step skips exp3(0) @ R when the handle does not turn: the rotation it keeps equals
    the product's (exp3(0) is exactly the identity)."""
    master = SimulatedMaster(TOUCH, MasterDynamics(), 0.001)
    master.enable()
    master.rotation = pin.exp3(np.array([0.3, -0.2, 0.1]))
    before = master.rotation.copy()
    master.step(np.array([0.1, 0.0, -0.2, 0.0, 0.0, 0.0]))
    assert np.array_equal(pin.exp3(np.zeros(3)), np.eye(3))
    assert np.array_equal(master.rotation, pin.exp3(np.zeros(3)) @ before)
    assert np.array_equal(master.angular_velocity, np.zeros(3))


def test_norm3_is_numpys_norm_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    for scale in (1e-6, 1e-3, 1.0, 1e3):
        for wrench in rng.normal(0.0, scale, (2000, 6)):
            values = wrench.tolist()
            assert _norm3(values) == float(np.linalg.norm(wrench[:3]))
            x, y, z = values[3:]
            assert math.sqrt(x * x + y * y + z * z) == float(np.linalg.norm(wrench[3:]))


def test_dot_is_matmuls_product_bit_for_bit() -> None:
    """The mapping and the master take 3x3 products with np.dot (less per-call cost than @):
    the same BLAS product, the same bits, transposed operands included."""
    rng = np.random.default_rng(5)
    for _ in range(5000):
        a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        assert np.array_equal(np.dot(a, b), a @ b)
        assert np.array_equal(np.dot(a, b.T), a @ b.T)
