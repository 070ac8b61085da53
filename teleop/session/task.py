"""Cooperative mode with a task sequence of virtual fixtures (seed slides 63-66; teleop/task/).

A tick, in this order:
  1. the injected faults of this tick are applied to the sensors;
  2. the operator's hand wrench from its plan (as in cooperative mode);
  3. the slave side steps (hand wrench, tissue force, physics, sensors);
  4. on master-loop cycles: the scaling turns the handle force into the tool twist;
  5. the task: its current phase's condition, read on this tick's tool pose, sensed tip force and
     the operator's script segment; when it holds, the next phase's constraints are selected
     (from this tick's controller cycle on) and the change is an event;
  6. on controller cycles: the constrained controller, with the phase's fixtures;
  7. every channel of the tick, `task/phase` (the phase's index) included, to the trace buffers.
"""

from __future__ import annotations

import math

import numpy as np

from core.so3 import rotation_rows
from teleop.session.build import Session
from teleop.session.cooperative import CooperativePipeline
from teleop.session.stopwatch import CONTROLLER, MASTER_LOOP, OPERATOR, PHYSICS, TRACE
from teleop.task.sequence import TaskView

PHASE_CHANNEL = "task/phase"


class TaskPipeline(CooperativePipeline):
    def __init__(self, session: Session) -> None:
        super().__init__(session)
        self.task, self.task_constraints = session.task, session.task_constraints
        self.view = TaskView(session.config.task.pad.needle)
        self._pose = np.eye(4)
        self.phase_ring = session.trace.channel(PHASE_CHANNEL, 1)
        session.trace.names[PHASE_CHANNEL] = ["phase index"]
        session.trace.event(0, f"task: {self.task.phase.name}", "INFO")

    def tick(self, k: int) -> None:
        robot, watch = self.robot, self.watch
        tip_xyz, tip_quaternion = robot.tip_xyz(), robot.tip_quaternion()
        self.inject(k)
        watch.skip()
        hand = self.hand(tip_xyz)
        self.hand_ceiling(k)
        watch.lap(OPERATOR)
        self.physics(hand)
        watch.lap(PHYSICS)
        if not self.schedule.slave_stall:
            self.sense(k)
        watch.lap(MASTER_LOOP)
        self.advance_task(k)
        self.control(k)
        watch.lap(CONTROLLER)
        self.record(k, hand, tip_xyz, tip_quaternion)
        self.phase_ring[k % self.rows, 0] = self.task.index
        watch.lap(TRACE)

    def advance_task(self, k: int) -> None:
        """The current phase's condition on the tool's pose after this tick's physics; a change
        selects the next phase's constraints and is an event."""
        pose = self._pose
        pose[:3, :3] = rotation_rows(*self.robot.tip_quaternion())
        pose[:3, 3] = self.robot.tip_xyz()
        fx, fy, fz = self.slave.tip_force_sensed
        force = math.sqrt(fx * fx + fy * fy + fz * fz)
        self.view.update(pose, force if math.isfinite(force) else 0.0, self.operator.plan.segment_value)
        text = self.task.observe(self.view)
        if text is not None:
            self.task_constraints.select(self.task.index)
            self.session.trace.event(k, text, "INFO")
