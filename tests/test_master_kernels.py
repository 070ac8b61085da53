"""The master side's float kernels against their array references, bit for bit: the simulated
master's step and end stop, and the 3-norm the safety layer takes (numpy's summation order).
A trace of a teleoperated session is then the same whichever form runs."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from compliance import FixtureSet, plane_forbidden_region, point_attractor
from haptics import (
    Buttons,
    MasterDynamics,
    MasterLoop,
    SafetyLayer,
    SafetyParams,
    SimulatedMaster,
    device_spec,
)
from haptics.passivity import PassivityController, PassivityParams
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


_SPECIALS = (math.nan, math.inf, -math.inf, 1e200, -1e200, 1e-310, 0.0, -0.0, 5e153)


def _adversarial_cycle(rng: np.random.Generator) -> tuple[np.ndarray, bool, np.ndarray, bool]:
    """A command (zero in 30 % of cycles, a NaN, +-inf, a huge, subnormal or signed zero in
    some), a stale reading in 5 %, a velocity sometimes special too, a brake in 2 %."""
    command = rng.normal(0.0, 3.0, 6) * (rng.random() < 0.7)
    if rng.random() < 0.05:
        command[rng.integers(6)] = _SPECIALS[rng.integers(len(_SPECIALS))]
    velocity = rng.normal(0.0, 0.1, 3) * (1.0 + 20.0 * (rng.random() < 0.03))  # some above the brake's
    if rng.random() < 0.03:
        velocity[rng.integers(3)] = _SPECIALS[rng.integers(len(_SPECIALS))]
    return command, bool(rng.random() > 0.05), velocity, bool(rng.random() < 0.02)


def _events(layer: SafetyLayer) -> list[tuple[int, str, str, str]]:
    return [(event.tick, event.kind, event.phase, repr(event.value)) for event in layer.events]


def test_safety_apply_is_the_array_reference_bit_for_bit() -> None:
    """`apply` (floats, idle episodes skipped) against `apply_reference` (the numpy form it replaced)
    on adversarial cycles: the wrenches, rendered shares, events and counts, bit for bit."""
    rng = np.random.default_rng(5)
    kinds: set[str] = set()
    with np.errstate(over="ignore", invalid="ignore"):  # the huge values overflow, as they may
        _agree_on_adversarial_cycles(rng, kinds)
    assert kinds == set(SafetyLayer(TOUCH).episodes)  # every stage acted somewhere


def _agree_on_adversarial_cycles(rng: np.random.Generator, kinds: set[str]) -> None:
    for trial in range(40):
        # Every other layer times out its start-up gate and its watchdog soon (both acting).
        params = SafetyParams(startup_timeout=0.05, watchdog_cycles=2) if trial % 2 else SafetyParams()
        fast, reference = SafetyLayer(TOUCH, params), SafetyLayer(TOUCH, params)
        for tick in range(300):
            command, fresh, velocity, brake = _adversarial_cycle(rng)
            fresh = fresh and tick % 100 > 12  # a stale burst past the default watchdog's 10
            out = fast.apply(tick, command, fresh, velocity, brake)
            expected = reference.apply_reference(tick, command.copy(), fresh, velocity.copy(), brake)
            assert out.tobytes() == expected.tobytes(), tick
            assert np.float64(fast.share).tobytes() == np.float64(reference.share).tobytes()
        assert _events(fast) == _events(reference)
        assert fast.counts == reference.counts
        kinds |= {kind for kind, cycles in fast.counts.items() if cycles}


def _loop(seed: int) -> tuple[MasterLoop, SimulatedMaster]:
    """A loop over a random master with a timed floor kept updated, an attractor and passivity."""
    rng = np.random.default_rng(seed)
    master = SimulatedMaster(TOUCH, MasterDynamics(), 0.001)
    master.enable()
    master.position = rng.normal(0.0, 0.005, 3)
    master.velocity = rng.normal(0.0, 0.05, 3)
    floor = plane_forbidden_region("floor", [0, 0, 0], [0, 0, 1], stiffness=300.0, timeout_cycles=15)
    fixtures = FixtureSet([floor, point_attractor("home", [0.0, 0.0, 0.002], stiffness=20.0)])
    passivity = PassivityController(PassivityParams(), TOUCH.max_damping, 0.001)
    return MasterLoop(master, fixtures, SafetyLayer(TOUCH), ["floor"], passivity), master


def test_master_loop_step_is_the_array_reference_bit_for_bit() -> None:
    """`step` against `step_reference` on two equal loops: random feedback (some non-finite,
    some huge), a stalling updater (the floor expires), the operator leaving, stale cycles and
    brakes; the commands before and after safety, the masters' states and the events."""
    with np.errstate(over="ignore", invalid="ignore"):
        expired, damped = _loops_agree()
    assert expired and damped  # the floor's timeout and the passivity damping were exercised


def _loops_agree() -> tuple[int, int]:
    expired = damped = 0
    for seed in range(6):
        rng = np.random.default_rng(100 + seed)
        (fast, fast_master), (reference, reference_master) = _loop(seed), _loop(seed)
        for tick in range(250):
            feedback, fresh, _, brake = _adversarial_cycle(rng)
            present, alive = bool(rng.random() > 0.05), tick % 80 < 50  # 30-cycle stalls
            for master in (fast_master, reference_master):
                master.set_buttons(Buttons(operator_present=present))
            out = fast.step(tick, feedback[:3].copy(), alive, fresh, brake)
            expected = reference.step_reference(tick, feedback[:3].copy(), alive, fresh, brake)
            assert out.tobytes() == expected.tobytes(), tick
            assert fast.command_before_safety.tobytes() == reference.command_before_safety.tobytes()
            assert np.asarray(fast.feedback_force).tobytes() == np.asarray(reference.feedback_force).tobytes()
            fast_master.step(rng.normal(0.0, 0.5, 6))
            reference_master.position, reference_master.velocity = fast_master.position, fast_master.velocity
            reference_master.rotation = fast_master.rotation
            assert fast.passivity.energy == reference.passivity.energy
            damped += fast.passivity.damping > 0.0
        assert fast.safety.log.events == reference.safety.log.events
        expired += any(event.kind == "fixture_expired:floor" for event in fast.safety.log.events)
    return expired, damped
