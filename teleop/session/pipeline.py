"""What the session modes share: `Pipeline`, the fault injection, the physics steps and the
tissue's record (every mode); `RobotPipeline`, the controller cycle and the trace row of the
modes with a robot (cooperative, teleoperated; freehand has none).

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
from teleop.session.anatomy import tool_axis
from teleop.session.build import Session
from teleop.session.channels import STATUS_CODE
from teleop.session.config import TICK_S
from teleop.session.stopwatch import Stopwatch
from teleop.supervision import OVER_SPEED_FACTOR
from teleop.trace_rows import row_writer

CEILING_EVENTS = 20  # the hand-force-ceiling episodes given an event each


class Pipeline:
    def __init__(self, session: Session, hand_start: np.ndarray) -> None:
        """`hand_start` (m, world): where the operator's hand holds."""
        self.session = session
        config = session.config
        self.slave, self.robot = session.slave, session.robot
        self.supervisor, self.schedule = session.supervisor, session.schedule
        # no fault windows: every tick's injection would write the sensors' own defaults again
        self.faulted = bool(config.faults)
        self.operator = session.operator_from(hand_start)
        self.substeps = config.physics_substeps
        self.watch = Stopwatch()
        self.failures: int | None = None  # controller cycles that were not optimal (None: no controller)
        self.tissues = session.tissues
        self.tissue_state: tuple[float, ...] = self._tissue_states()
        self.faults_seen = [0] * len(self.tissues)  # each tissue's failures (tears) already reported
        self.colliding = self.slave.phantom_body is not None  # a phantom in the physics
        self.contact_row: tuple[float, ...] = (0.0, 0.0) if self.colliding else ()
        self.phantom_contacts = 0  # episodes of the phantom's walls pushing on the tool
        self.rows = session.trace.chunk_ticks  # tick k's trace row: k % rows (the rings hold a chunk)
        # the frame's row of tick k: write_row((k % rows) * row_bytes, *values), one call
        self.write_row, self.row_bytes = row_writer(session.frame)
        self.scene_every = session.scene.every  # the scene's rows: on the ticks it divides
        self.ceiling_seen = 0  # the hand's force-ceiling episodes already in the trace's events
        self.saturations_seen = 0  # the tip sensor's clipped readings already in the trace
        self.anatomy = session.anatomy  # `anatomy/clearance`'s gauge (None: no channel)

    def anatomy_row(self, tip_xyz, tip_quaternion) -> tuple[float, ...]:
        """`anatomy/clearance` of this tick's tip pose (empty without the channel)."""
        if self.anatomy is None:
            return ()
        return (self.anatomy.clearance(tip_xyz, tool_axis(tip_quaternion)),)

    def tick(self, k: int) -> None:
        raise NotImplementedError

    def max_tracking_error(self) -> float | None:
        """The largest master-to-slave tracking error (m) of the run; None where the mode has no
        master to track."""
        return None

    def inject(self, k: int) -> None:
        """The fault schedule's state at this tick, applied to the sensors."""
        if not self.faulted:
            return
        schedule = self.schedule
        schedule.at(k)
        self.slave.tip_sensor.dead = schedule.tip_sensor_dead
        self.slave.handle_sensor.dead = schedule.handle_sensor_dead
        self.slave.tip_sensor.offset = schedule.tip_sensor_bias
        self.supervisor.biased(k, schedule.tip_sensor_biased)

    def hand_ceiling(self, k: int) -> None:
        """An event when the hand's force ceiling begins to bind (the first CEILING_EVENTS of
        them; the summary counts every one)."""
        operator = self.operator
        if operator.ceiling_episodes == self.ceiling_seen:
            return
        self.ceiling_seen = operator.ceiling_episodes
        if self.ceiling_seen <= CEILING_EVENTS:
            more = (
                "; further episodes are counted in the summary only"
                if self.ceiling_seen == CEILING_EVENTS
                else ""
            )
            ceiling = operator.params.force_ceiling
            self.session.trace.event(
                k, f"hand force ceiling: the hand's force cut to {ceiling:g} N{more}", "WARN"
            )

    def physics(self, handle_wrench: tuple[float, ...] | None = None) -> None:
        """The physics steps of one tick, with the hand's wrench on the handle (None: no hand)."""
        for _ in range(self.substeps):
            self.slave.step(handle_wrench)

    def saturated(self) -> float:
        """`tip/sensor_saturated` of this tick: 1.0 when a reading of any of its physics steps was
        clipped at the tip sensor's range."""
        clipped = self.slave.tip_sensor.saturations
        seen, self.saturations_seen = self.saturations_seen, clipped
        return 1.0 if clipped > seen else 0.0

    def record_tissue(self, k: int) -> None:
        """The tissues' records of this tick, an event for each new failure (a tear), and the
        phantom's contact forces when it collides."""
        if self.tissues:
            self.tissue_state = self._tissue_states()
            seen = self.faults_seen
            for i, tissue in enumerate(self.tissues):
                if tissue.faults > seen[i]:
                    seen[i] = tissue.faults
                    text = tissue.fault_text()
                    named = text if tissue.name is None else f"{tissue.name}: {text}"
                    self.session.trace.event(k, named, "ERROR")
        if self.colliding:
            self._phantom_contact(k)

    def _phantom_contact(self, k: int) -> None:
        """The phantom's contact forces on the tool this tick, and an event when its walls start
        or stop pushing (a WARN: the anatomy touched, on the tip bead or on the shaft)."""
        was = self.contact_row[0] > 0.0 or self.contact_row[1] > 0.0
        self.contact_row = on_tip, on_rest = self.slave.phantom_contact()
        now = on_tip > 0.0 or on_rest > 0.0
        if now and not was:
            self.phantom_contacts += 1
            where = f"{on_tip * 1e3:.3g} mN on the tip bead, {on_rest * 1e3:.3g} mN on shaft and handle"
            self.session.trace.event(k, f"phantom contact: {where}", "WARN")
        elif was and not now:
            self.session.trace.event(k, "phantom contact ended", "INFO")

    def _tissue_states(self) -> tuple[float, ...]:
        """The tissues' records, one after the other (the frame's order)."""
        tissues = self.tissues
        if len(tissues) == 1:
            return tissues[0].state()
        if len(tissues) == 2:  # a membrane on its substrate: no generator a tick
            return tissues[0].state() + tissues[1].state()
        return tuple(value for tissue in tissues for value in tissue.state())


class RobotPipeline(Pipeline):
    """A mode with a robot: its scaler, its controller cycle, the trace row of `FRAME`."""

    def __init__(
        self, session: Session, scaler: CooperativeScaler | TeleopScaler, hand_start: np.ndarray
    ) -> None:
        """`scaler`: the mode's; `hand_start` (m, world): where the operator's hand holds."""
        super().__init__(session, hand_start)
        config = session.config
        self.scaler = scaler
        self.master_every, self.control_every = config.master_every, config.control_every
        self.servo_steps = config.control_every * config.physics_substeps
        self.failures = 0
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
        self.boundaries = session.boundaries
        self.clearance_row: tuple[float, ...] = (math.nan,) if self.boundaries else ()
        self.boundary_row: tuple[float, ...] = (0.0, 0.0) if self.boundaries else ()  # rows, us
        self._target = Targets(tip=self.target_tip)  # the tip target updated in place
        # The measured tip's motion over one tick, squared, past which it outran the speed bound.
        self._over_speed = (config.sim.max_tip_speed * OVER_SPEED_FACTOR * TICK_S) ** 2
        self._measured_tip = self.robot.tip_xyz()  # the last tick's (before physics)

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
            self.boundary_row = (
                float(sum(boundary.rows_written for boundary in self.boundaries)),
                sum(boundary.write_us for boundary in self.boundaries),
            )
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
        # At this q; dot: @'s bits at less overhead.
        vx, vy, vz, wx, wy, wz = self.session.controller.state.jacobian.dot(dq).tolist()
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
        self.watch_speed(k, tip_xyz)
        self.record_tissue(k)
        status, solution, slave, operator = self.scaler.status, self.solution, self.slave, self.operator
        exact = slave.tip_wrench
        row = k % self.rows
        self.write_row(
            row * self.row_bytes,
            *hand,
            *slave.tip_force_sensed,
            self.saturated(),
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
            *operator.target_xyz,
            operator.plan.segment_value,
            *self.tissue_state,
            *self.clearance_row,
            *self.contact_row,
            *self.boundary_row,
            *self.anatomy_row(tip_xyz, tip_quaternion),
        )
        if not k % self.scene_every:
            self.session.scene.record(k, row, self.q)

    def watch_speed(self, k: int, tip_xyz: tuple[float, float, float]) -> None:
        """The measured tip's speed since the last tick against the robot's bound: the bounds on
        the command (`bounded`, the scaler's) do not see what the plant does (a servo limit
        cycle, a contact pushing the tool), so the plant's own motion is watched too. The pose is
        the one before this tick's physics: tick k reports tick k-1's motion (the run's last
        physics step is not checked). The linear speed only: the angular bound is not watched
        on the plant (docs/safety.md)."""
        (x, y, z), (px, py, pz) = tip_xyz, self._measured_tip
        self._measured_tip = tip_xyz
        moved = (x - px) * (x - px) + (y - py) * (y - py) + (z - pz) * (z - pz)
        over = moved > self._over_speed
        if over or self.supervisor.over_speed_active:
            self.supervisor.moved(k, over, math.sqrt(moved) / TICK_S)

    def set_target(self, twist: Sequence[float]) -> None:
        """The controller's tip target: the twist (6 values, m/s and rad/s) over one controller
        period."""
        # In floats: numpy would convert a tuple, and the trace row takes floats faster than
        # numpy scalars.
        values = twist.tolist() if isinstance(twist, np.ndarray) else twist
        dt = self.session.control_dt
        self.target_tip[:] = [v * dt for v in values]
        self.twist_values = tuple(values)
