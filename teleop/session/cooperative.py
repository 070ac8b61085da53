"""Cooperative (steady-hand) mode: the hand holds the tool; its force, sensed at the handle,
drives the robot through uForce admittance (seed slides 91-93).

A tick, in this order:
  1. the injected faults of this tick are applied to the sensors;
  2. the operator's hand wrench from its plan, what it sees of the tip (delayed) and the
     handle (tip) state of the last tick;
  3. the slave side steps: hand wrench on the handle, tissue force on the tip, physics, sensors;
     the tip reading goes into the tip-force filters, the handle's into its miss count;
  4. on master-loop cycles: uForce scaling, the speed bound and tip-force limiting turn the
     sensed handle force and the tip-force estimate into the tool twist (a dead handle sensor
     holds the tool, the limit alone may back it off);
  5. on controller cycles: the constrained controller turns the twist into a joint step;
  6. every channel of the tick is written to the trace buffers.
A stalled slave (an injected fault) delivers no reading and runs neither 4 nor 5: the servos
hold their setpoint.
"""

from __future__ import annotations

import math

from teleop.session.build import Session
from teleop.session.config import TICK_S
from teleop.session.pipeline import RobotPipeline
from teleop.session.stopwatch import CONTROLLER, MASTER_LOOP, OPERATOR, PHYSICS, TRACE


class CooperativePipeline(RobotPipeline):
    def __init__(self, session: Session) -> None:
        scaler = session.config.scaling.build(session.speed, session.admission.spring_speed)
        super().__init__(session, scaler, session.robot.tip_point())  # the hand holds the handle
        self.previous_tip = self.robot.tip_xyz()
        self.rate = 1.0 / TICK_S
        self.handle_misses = 0
        self.max_misses = session.config.scaling.filter.max_misses

    def tick(self, k: int) -> None:
        robot, watch = self.robot, self.watch
        # The tip pose this tick's decisions use (and the trace records): before physics.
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
        self.control(k)
        watch.lap(CONTROLLER)
        self.record(k, hand, tip_xyz, tip_quaternion)
        watch.lap(TRACE)

    def hand(self, tip_xyz: tuple[float, float, float]) -> tuple[float, ...]:
        """The operator's wrench on the handle, from the handle's (tip's) pose and velocity; the
        eye looks at the tip."""
        (x, y, z), (px, py, pz), rate = tip_xyz, self.previous_tip, self.rate
        self.previous_tip = tip_xyz
        return self.operator.step(tip_xyz, ((x - px) * rate, (y - py) * rate, (z - pz) * rate), tip_xyz)

    def sense(self, k: int) -> None:
        """The tick's readings into the tip-force filters and the handle's miss count; the
        scaling on master-loop cycles."""
        self.scaler.observe(self.slave.tip_force_sensed)
        hx, hy, hz = self.slave.handle_force_sensed  # counted at every reading, as the tip's
        self.handle_misses = 0 if math.isfinite(hx + hy + hz) else self.handle_misses + 1
        if k % self.master_every == 0:
            self.scale(k)

    def scale(self, k: int) -> None:
        """The handle reading and the tip estimate -> the tool twist; what the supervisor watches."""
        slave, supervisor, status = self.slave, self.supervisor, self.scaler.status
        hx, hy, hz = slave.handle_force_sensed
        if not math.isfinite(hx + hy + hz):
            hx = hy = hz = 0.0  # a dropped handle sample: no intent this cycle
        handle_dead = self.handle_misses >= self.max_misses
        if self.schedule.non_finite_intent:
            hx = math.nan
        # No reading of the operator's intent: the tool holds (the limit may still back it off).
        twist = self.scaler.scale_values((hx, hy, hz, 0.0, 0.0, 0.0), hold=handle_dead)
        supervisor.sensed(k, status, slave.tip_sensor)
        supervisor.handle(k, handle_dead, self.handle_misses, slave.handle_sensor)
        supervisor.commanded(k, status)
        self.set_target(twist)
