"""Cooperative mode with a task sequence of virtual fixtures (seed slides 63-66; teleop/task/).

A tick is cooperative mode's (teleop/session/cooperative.py), in its order, with the task in
two of its steps:
  1. the injected faults of this tick are applied to the sensors;
  2. the operator's hand wrench from its plan (as in cooperative mode);
  3. the slave side steps (hand wrench, tissue force, physics, sensors; the tip reading into
     the tip-force filters);
  4. on master-loop cycles: the scaling turns the handle force into the tool twist;
  5. `control`: first the task: its current phase's condition, read on this tick's tool pose,
     the tip-force estimate (the scaler's filtered force) and the operator's script segment;
     when it holds, the next phase's constraints are selected (from this tick's controller
     cycle on) and the change is an event; then, on controller cycles, the constrained
     controller with the phase's fixtures;
  6. `record`: every channel of the tick, `task/phase` (the phase's index) included; on the
     run's last tick, a task stopped short of its last phase is a WARN event naming the phase
     and its unmet condition (the summary's `task_phase`, `task_completed`).
"""

from __future__ import annotations

import math

import numpy as np

from core.so3 import rotation_rows
from teleop.session.build import Session
from teleop.session.cooperative import CooperativePipeline
from teleop.task.sequence import TaskView

PHASE_CHANNEL = "task/phase"


class TaskPipeline(CooperativePipeline):
    def __init__(self, session: Session) -> None:
        super().__init__(session)
        self.task, self.task_constraints = session.task, session.task_constraints
        self.view = TaskView(session.config.task.pad.needle)
        self._pose = np.eye(4)
        self.last_tick = session.ticks - 1
        self.phase_ring = session.trace.channel(PHASE_CHANNEL, 1)
        # the series' names, as the session's build names its channels (the trace's one way)
        session.trace.names.update({PHASE_CHANNEL: ["phase index"]})
        session.trace.event(0, f"task: {self.task.phase.name}", "INFO")

    def control(self, k: int) -> None:
        """The task's phase (step 5), then the controller cycle with its fixtures. A stalled slave
        delivers no reading: the phase waits (a stale estimate must not count toward a force
        condition's persistence)."""
        if not self.schedule.slave_stall:
            self.advance_task(k)
        super().control(k)

    def record(self, k: int, hand, tip_xyz, tip_quaternion) -> None:
        """The tick's channels and its phase; at the run's end, a stuck task's warning."""
        super().record(k, hand, tip_xyz, tip_quaternion)
        self.phase_ring[k % self.rows, 0] = self.task.index
        if k == self.last_tick:
            unmet = self.task.unmet()
            if unmet is not None:
                self.session.trace.event(k, unmet, "WARN")

    def advance_task(self, k: int) -> None:
        """The current phase's condition on the tool's pose after this tick's physics; a change
        selects the next phase's constraints and is an event."""
        pose = self._pose
        pose[:3, :3] = rotation_rows(*self.robot.tip_quaternion())
        pose[:3, 3] = self.robot.tip_xyz()
        fx, fy, fz = self.scaler.status.filtered_force
        force = math.sqrt(fx * fx + fy * fy + fz * fz)
        self.view.update(pose, force if math.isfinite(force) else 0.0, self.operator.plan.segment_value)
        text = self.task.observe(self.view)
        if text is not None:
            self.task_constraints.select(self.task.index)
            self.session.trace.event(k, text, "INFO")
