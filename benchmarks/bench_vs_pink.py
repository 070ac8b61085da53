"""Ours against Pink (pin-pink, the `bench` extra) on the same frame-plus-posture task with the
same limits (position limits at gain 0.5, velocity limits), both with daqp, in one run.
One JSON line: per-step medians and the largest difference of the velocity solutions."""

from __future__ import annotations

import json
import time

import numpy as np
import pink
import pinocchio as pin
from pink.limits import ConfigurationLimit, VelocityLimit
from pink.tasks import FrameTask, PostureTask

from sims.robots import ARM_HOME
from sims.urdf import iiwa_tool_urdf
from teleop.controller import ConstrainedController, PoseTracking, PostureTarget, Targets

DT = 0.001


def main() -> None:
    model = pin.buildModelFromXML(iiwa_tool_urdf())
    tip = model.getFrameId("tool_tip")
    data = model.createData()
    pin.framesForwardKinematics(model, data, ARM_HOME)
    start = data.oMf[tip].copy()

    frame_task = FrameTask("tool_tip", position_cost=1.0, orientation_cost=0.5)
    posture_task = PostureTask(cost=1e-3)
    posture_task.set_target(ARM_HOME)
    limits = [ConfigurationLimit(model, config_limit_gain=0.5), VelocityLimit(model)]
    pose = PoseTracking(start, position_cost=1.0, orientation_cost=0.5)
    objectives = [pose, PostureTarget(ARM_HOME, cost=1e-3)]
    ours = ConstrainedController(model, tip, objectives, dt=DT, limit_gain=0.5)

    targets = Targets()  # the pose is PoseTracking's own (set_target), as Pink's FrameTask's
    q_pink, q_ours = ARM_HOME.copy(), ARM_HOME.copy()
    pink_us, ours_us, differences = [], [], []
    for tick in range(2000):
        target = start.copy()
        target.translation = start.translation + 0.01 * np.array(
            [np.sin(tick / 200), np.cos(tick / 200) - 1, 0.3 * np.sin(tick / 100)]
        )
        frame_task.set_target(target)  # both targets set outside the timed step
        pose.set_target(target)

        begin = time.perf_counter()
        configuration = pink.Configuration(model, data, q_pink)
        velocity_pink = pink.solve_ik(
            configuration, [frame_task, posture_task], DT, solver="daqp", limits=limits
        )
        pink_us.append((time.perf_counter() - begin) * 1e6)

        begin = time.perf_counter()
        solution = ours.step(q_ours, targets)
        ours_us.append((time.perf_counter() - begin) * 1e6)

        # Same state for both, so the solutions are comparable step by step.
        differences.append(float(np.max(np.abs(solution.q_dot - velocity_pink))))
        q_pink = q_pink + velocity_pink * DT
        q_ours = q_pink.copy()

    ours_p50, pink_p50 = float(np.median(ours_us)), float(np.median(pink_us))
    print(
        json.dumps(
            {
                "ours_p50_us": round(ours_p50, 1),
                "pink_p50_us": round(pink_p50, 1),
                "speedup": round(pink_p50 / ours_p50, 2),
                "max_solution_diff": float(f"{max(differences):.3g}"),
            }
        )
    )


if __name__ == "__main__":
    main()
