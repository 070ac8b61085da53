"""Physics steps per second for each robot with tool, tissue contact and both sensors read every
1 ms step (the slave side of a session); one JSON line."""

from __future__ import annotations

import json
import time

import numpy as np

from sims.contact import HuntCrossleyParams, SlabContact
from sims.robots import make_arm, make_steady_hand
from sims.sensor import SensorModel, SensorParams
from sims.slave import SlaveSide
from sims.world import World


def steps_per_second(make, steps: int = 10_000) -> float:
    world = World()
    robot = make(world)
    tip = robot.tip_point()
    slab = SlabContact(tip + np.array([0.0, 0.0, 0.0005]), [0.0, 0.0, 1.0], HuntCrossleyParams())
    side = SlaveSide(
        world, robot, slab, SensorModel(SensorParams(), 1, 1e-3), SensorModel(SensorParams(), 2, 1e-3)
    )
    for _ in range(500):
        side.step()
    rates = []
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(steps):
            side.step()
        rates.append(steps / (time.perf_counter() - start))
    assert slab.force_magnitude > 0.0  # the tip is in contact throughout
    world.close()
    return float(np.median(rates))


def main() -> None:
    print(
        json.dumps(
            {
                "arm_steps_per_s": round(steps_per_second(make_arm)),
                "steady_hand_steps_per_s": round(steps_per_second(make_steady_hand)),
            }
        )
    )


if __name__ == "__main__":
    main()
