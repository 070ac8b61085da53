"""Master -> slave mapping: scaled relative translation, rotation with offset, no jumps."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from teleop.mapping import TeleopMapping


def test_scaled_translation_and_offset_rotation() -> None:
    mapping = TeleopMapping(scale=0.2)
    master_r = pin.rpy.rpyToMatrix(0.1, 0.2, 0.3)
    slave_r = pin.rpy.rpyToMatrix(-0.5, 0.0, 1.0)
    mapping.engage(np.array([0.01, 0.02, 0.03]), master_r, np.array([0.6, 0.0, 0.3]), slave_r)
    position, rotation = mapping.desired(np.array([0.02, 0.02, 0.01]), master_r)
    np.testing.assert_allclose(position, [0.6 + 0.002, 0.0, 0.3 - 0.004])
    np.testing.assert_allclose(rotation, slave_r, atol=1e-15)  # no master rotation: none here
    turn = pin.exp3(np.array([0.0, 0.0, 0.2]))
    _, rotated = mapping.desired(np.zeros(3), turn @ master_r)
    np.testing.assert_allclose(rotated, turn @ slave_r, atol=1e-12)  # world rotation carried over

    # The slave's desired position mapped back is the master's: 0.02 - 0.01 / 0.2 ... by hand:
    # p_m0 + (p_s - p_s0) / s = [0.01, 0.02, 0.03] + [0.002, 0, -0.004] / 0.2.
    np.testing.assert_allclose(mapping.slave_in_master(tuple(position)), [0.02, 0.02, 0.01], atol=1e-15)


def test_clutch_holds_and_reengage_does_not_jump() -> None:
    mapping = TeleopMapping(scale=0.2)
    mapping.engage(np.zeros(3), np.eye(3), np.array([0.6, 0, 0.3]), np.eye(3))
    before, _ = mapping.desired(np.array([0.01, 0, 0]), np.eye(3))
    mapping.disengage()
    held, _ = mapping.desired(np.array([0.05, 0.05, 0]), np.eye(3))  # the hand repositions
    np.testing.assert_array_equal(held, before)
    mapping.engage(np.array([0.05, 0.05, 0]), np.eye(3), before, np.eye(3))
    after, _ = mapping.desired(np.array([0.05, 0.05, 0]), np.eye(3))
    np.testing.assert_array_equal(after, before)  # no jump at engage
    moved, _ = mapping.desired(np.array([0.06, 0.05, 0]), np.eye(3))
    np.testing.assert_allclose(moved - before, [0.002, 0, 0], atol=1e-15)


def test_locks() -> None:
    mapping = TeleopMapping(scale=0.5, lock_rotation=True)
    mapping.engage(np.zeros(3), np.eye(3), np.zeros(3), np.eye(3))
    position, rotation = mapping.desired(np.array([0.01, 0, 0]), pin.exp3(np.array([0.3, 0, 0])))
    np.testing.assert_allclose(position, [0.005, 0, 0])
    np.testing.assert_array_equal(rotation, np.eye(3))


def _rotation_step(rng: np.random.Generator, rotation: np.ndarray) -> None:
    """The master's rotation, changed in place (the device's buffer): a small turn in 30 % of
    cycles, back to the identity or to its sign-flipped zeros (-0.0: other bits, the same
    value) in some, NaN in a few; otherwise the handle is still (the cached product)."""
    draw = rng.random()
    if draw < 0.3:
        rotation[:] = pin.exp3(rng.normal(size=3) * 0.01) @ rotation
    elif draw < 0.31:
        rotation[:] = np.eye(3)
    elif draw < 0.32:
        rotation[rotation == 0.0] *= -1.0
    elif draw < 0.322:
        rotation[rng.integers(3), rng.integers(3)] = np.nan


def test_desired_is_the_array_reference_bit_for_bit() -> None:
    """`desired` (floats, the rotation's product cached on its bits) against
    `desired_reference` (the numpy form it replaced) over random engages, clutches and rotation locks,
    with a master rotation mutated in place: every pose, bit for bit."""
    rng = np.random.default_rng(3)
    fast, reference = TeleopMapping(0.2), TeleopMapping(0.2)
    rotation, position, recomputed = np.eye(3), np.zeros(3), 0
    for _ in range(6000):
        draw = rng.random()
        if draw < 0.01:
            start = (
                position.copy(),
                rotation.copy(),
                rng.normal(size=3) * 0.01,
                pin.exp3(rng.normal(size=3)),
            )
            fast.engage(*start)
            reference.engage(*start)
        elif draw < 0.015:
            fast.disengage()
            reference.disengage()
        elif draw < 0.02:
            fast.lock_rotation = reference.lock_rotation = not fast.lock_rotation
        _rotation_step(rng, rotation)
        position = position + rng.normal(size=3) * 1e-4
        before = fast.desired_rotation
        got, expected = fast.desired(position, rotation), reference.desired_reference(position, rotation)
        recomputed += fast.desired_rotation is not before
        assert got[0].tobytes() == expected[0].tobytes() and got[1].tobytes() == expected[1].tobytes()
    assert 500 < recomputed < 3000  # both the cached product and new ones were compared
