"""What both session modes share: the controller cycle, the physics steps and the trace row.

A mode is a subclass whose `tick(k)` reads top to bottom in its documented order; its
`watch` (a `Stopwatch`) takes the wall time of each stage at the boundaries between them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from scaling import CooperativeScaler, TeleopScaler
from teleop.controller import ControlSolution, SolveStatus, Targets
from teleop.session.build import Session
from teleop.session.channels import STATUS_CODE
from teleop.session.stopwatch import Stopwatch


class Pipeline:
    def __init__(
        self, session: Session, scaler: CooperativeScaler | TeleopScaler, hand_start: np.ndarray
    ) -> None:
        """`scaler`: the mode's; `hand_start` (m, world): where the operator's hand holds."""
        self.session = session
        config = session.config
        self.slave, self.robot, self.scaler = session.slave, session.robot, scaler
        self.supervisor, self.schedule = session.supervisor, session.schedule
        self.operator = session.operator_from(hand_start)
        self.master_every, self.control_every = config.master_every, config.control_every
        self.substeps = config.physics_substeps
        self.servo_steps = config.control_every * config.physics_substeps
        self.watch = Stopwatch()
        self.failures = 0  # controller cycles that were not optimal
        # The step's largest tip displacement and rotation, squared: the bounds over one period.
        period = session.control_dt
        self._step_linear = (config.sim.max_tip_speed * period) ** 2
        self._step_angular = (config.sim.max_tip_angular_speed * period) ** 2
        self.last_cycle = 0  # the tick of the last controller cycle
        self.status_code = 0.0
        # The commanded configuration: its one owner. The robot's servo interpolates toward it.
        self.q = self.robot.measured_jp()
        self.target_tip = np.zeros(6)  # the tip target (twist x controller period), in place
        dof = session.model.nv  # dq is a tangent vector
        self.solution = ControlSolution(np.zeros(dof), np.zeros(dof), SolveStatus.OPTIMAL, 0.0, 0.0)
        self.twist_values: tuple[float, ...] = (0.0,) * 6
        self.tissue = session.tissue
        self.tissue_state: tuple[float, ...] = () if self.tissue is None else self.tissue.state()
        self.faults_seen = 0  # the tissue's failures (tears) already reported
        self.boundaries = session.boundaries
        self.clearance_row: tuple[float, ...] = (math.nan,) if self.boundaries else ()
        self._target = Targets(tip=self.target_tip)  # the tip target updated in place
        self.rows = session.trace.chunk_ticks  # tick k's trace row: k % rows (the rings hold a chunk)
        self.saturations_seen = 0  # the tip sensor's clipped readings already in the trace

    def tick(self, k: int) -> None:
        raise NotImplementedError

    def max_tracking_error(self) -> float | None:
        """The largest master-to-slave tracking error (m) of the run; None where the mode has no
        master to track."""
        return None

    def inject(self, k: int) -> None:
        """The fault schedule's state at this tick, applied to the sensors."""
        schedule = self.schedule
        schedule.at(k)
        self.slave.tip_sensor.dead = schedule.tip_sensor_dead
        self.slave.handle_sensor.dead = schedule.handle_sensor_dead
        self.slave.tip_sensor.offset = schedule.tip_sensor_bias
        self.supervisor.biased(k, schedule.tip_sensor_biased)

    def physics(self, handle_wrench: tuple[float, ...] | None = None) -> None:
        """The physics steps of one tick, with the hand's wrench on the handle (None: no hand)."""
        for _ in range(self.substeps):
            self.slave.step(handle_wrench)

    def control(self, k: int) -> None:
        """A controller cycle on its ticks (none while the slave stalls): the QP's joint step,
        never sent on if non-finite, interpolated over the physics steps of the period. The
        slave's watchdog counts the ticks since the last cycle."""
        if k % self.control_every or self.schedule.slave_stall:
            self.supervisor.slave_cycle(k, k - self.last_cycle, self.control_every)
            return
        self.last_cycle = k
        self.supervisor.slave_cycle(k, 0, self.control_every)
        solution = self.session.controller.step(self.q, self._target)
        self.solution = solution
        if self.boundaries:
            self.clearance_row = (min(boundary.clearance for boundary in self.boundaries),)
        if solution.status is SolveStatus.OPTIMAL:
            self.status_code = 0.0
        else:
            self.status_code = STATUS_CODE[solution.status]
            self.failures += 1
        dq = self.bounded(k, solution.dq)  # None: a non-finite step
        self.supervisor.solved(k, solution.status, dq is not None)
        if dq is not None:
            # The joint bounds of the QP keep q within the limits (the robot checks it).
            self.q = pin.integrate(self.session.model, self.q, dq)
            self.robot.interpolate_jp(self.q, self.servo_steps)

    def bounded(self, k: int, dq: np.ndarray) -> np.ndarray | None:
        """The joint step within the robot's tip speed bound (None if it is not finite):
        constraints (a band returning in a cycle, a boundary pushing the tool out) may ask
        faster than the bounded target did, and the robot's bound wins; the step is scaled, its
        direction kept."""
        vx, vy, vz, wx, wy, wz = (self.session.controller.state.jacobian @ dq).tolist()  # at this q
        linear, angular = vx * vx + vy * vy + vz * vz, wx * wx + wy * wy + wz * wz
        if linear <= self._step_linear and angular <= self._step_angular:  # the usual case
            self.supervisor.step_bounded(k, False, 0.0)
            return dq
        if not math.isfinite(linear + angular):
            return None
        scale = min(1.0, math.sqrt(self._step_linear / linear) if linear else 1.0)
        scale = min(scale, math.sqrt(self._step_angular / angular) if angular else 1.0)
        speed = math.sqrt(linear) / self.session.control_dt
        self.supervisor.step_bounded(k, scale < 1.0, speed)
        return dq * scale

    def record(self, k: int, hand, tip_xyz, tip_quaternion) -> None:
        """The tick's row of every-tick channels (in the order of `channels.frame_layout`)."""
        session = self.session
        tissue = self.tissue
        if tissue is not None:
            self.tissue_state = tissue.state()
            if tissue.faults > self.faults_seen:
                self.faults_seen = tissue.faults
                session.trace.event(k, tissue.fault_text(), "ERROR")
        status, solution, slave = self.scaler.status, self.solution, self.slave
        exact = slave.tip_wrench
        clipped = slave.tip_sensor.saturations
        saturated = 1.0 if clipped > self.saturations_seen else 0.0  # any physics step of the tick
        self.saturations_seen = clipped
        session.frame[k % self.rows] = (
            *hand,
            *slave.tip_force_sensed,
            saturated,
            *status.filtered_force,
            exact[0],
            exact[1],
            exact[2],
            *slave.tissue_force,
            *tip_xyz,
            *tip_quaternion,
            self.status_code,
            solution.max_slack,
            *self.twist_values,
            *status.limit_factors,
            solution.solve_us,
            len(solution.active_rows),
            *self.operator.target_xyz,
            *self.tissue_state,
            *self.clearance_row,
        )
        session.scene.record(k, k % self.rows, self.q)

    def set_target(self, twist: Sequence[float]) -> None:
        """The controller's tip target: the twist (6 values, m/s and rad/s) over one controller
        period."""
        np.multiply(twist, self.session.control_dt, out=self.target_tip)
        self.twist_values = tuple(twist)
