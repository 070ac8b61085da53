"""Per-tick cost of each mode's full pipeline (filter + scaling + limiting), and of the
teleoperation master's tick (device dynamics, tip estimate -> feedback -> passivity -> safety ->
device, no fixtures); one JSON line. Each figure is the fastest of its rounds: on a shared
machine the others are the same work slowed by its neighbours."""

from __future__ import annotations

import json
import time

import numpy as np

from compliance import FixtureSet
from haptics import (
    MasterLoop,
    PassivityController,
    PassivityParams,
    SafetyLayer,
    SimulatedMaster,
    device_spec,
)
from scaling import (
    AdmittanceParams,
    CooperativeScaler,
    FeedbackParams,
    FilterParams,
    LateralParams,
    LimitParams,
    TeleopScaler,
)


def per_tick_us(step, ticks: int = 50_000, rounds: int = 5) -> float:
    samples = []
    for _ in range(rounds):
        start = time.perf_counter()
        for tick in range(ticks):
            step(tick)
        samples.append((time.perf_counter() - start) / ticks * 1e6)
    return min(samples)


def main() -> None:
    rng = np.random.default_rng(0)
    # Realistic inputs: a slowly varying mN-range tip force with 0.25 mN noise and rare spikes.
    count = 50_000
    readings = 0.004 + 0.002 * np.sin(np.linspace(0, 20, count))[:, None] + rng.normal(0, 0.00025, (count, 3))
    readings[::997] += 0.02
    handle = np.array([0.3, -0.2, -1.0, 0.01, 0.0, 0.0])
    filter_params = FilterParams()
    limit = LimitParams(f_max=0.0075, f_spring=0.0015)
    spring_speed = 0.002  # m/s; a session resolves it from its force loop (docs/safety.md)

    cooperative = CooperativeScaler(
        AdmittanceParams(), filter_params, limit, LateralParams(sensitivity=0.5), spring_speed=spring_speed
    )
    cooperative_us = per_tick_us(lambda tick: cooperative.step(handle, readings[tick]))

    teleop = TeleopScaler(FeedbackParams(), filter_params, limit, spring_speed=spring_speed)
    master_R_slave = np.eye(3)
    intent = (0.002, 0.0, -0.004, 0.0, 0.0, 0.0)

    def teleop_tick(tick: int) -> None:  # a reading, the feedback and the command of one tick
        teleop.observe(readings[tick])
        teleop.feedback_force(master_R_slave)
        teleop.command(intent)

    teleop_us = per_tick_us(teleop_tick)
    master_us = per_tick_us(_master_tick(readings, filter_params, limit, spring_speed))
    figures = {
        "cooperative_tick_us": cooperative_us,
        "teleop_tick_us": teleop_us,
        "master_tick_us": master_us,
    }
    print(json.dumps({name: round(value, 2) for name, value in figures.items()}))


def _master_tick(readings: np.ndarray, filter_params: FilterParams, limit: LimitParams, spring_speed: float):
    """A teleoperated session's master side at 1 kHz: the hand on the Touch, its dynamics, the
    tip reading into the filters and the master loop's cycle."""
    touch = device_spec("Touch")
    device = SimulatedMaster(touch)
    device.enable()
    passivity = PassivityController(PassivityParams(), touch.max_damping, 0.001)
    loop = MasterLoop(device, FixtureSet([]), SafetyLayer(touch), passivity=passivity)
    scaler = TeleopScaler(FeedbackParams(gamma=100.0), filter_params, limit, spring_speed=spring_speed)
    hand = np.array([0.05, -0.02, 0.1, 0.0, 0.0, 0.0])
    master_R_slave = np.eye(3)

    def tick(k: int) -> None:
        device.step(hand)
        scaler.observe(readings[k])
        loop.step(k, scaler.feedback_force(master_R_slave), True)

    return tick


if __name__ == "__main__":
    main()
