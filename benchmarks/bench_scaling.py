"""Per-tick cost of each mode's full pipeline (filter + scaling + limiting); one JSON line."""

from __future__ import annotations

import json
import time

import numpy as np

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
    return float(np.median(samples))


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

    print(
        json.dumps({"cooperative_tick_us": round(cooperative_us, 2), "teleop_tick_us": round(teleop_us, 2)})
    )


if __name__ == "__main__":
    main()
