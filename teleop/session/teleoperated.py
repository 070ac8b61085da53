"""Teleoperated mode: the hand moves a master device; the slave follows its mapped pose.

A tick, in this order:
  1. the injected faults of this tick are applied to the sensors;
  2. the hand's wrench on the master (from what it sees of the slave's tip, mapped into the
     master's frame), its clutch and presence buttons;
  3. the mapping's state machine: clutch pressed -> the slave holds; released -> engage;
  4. the master's dynamics step;
  5. on controller cycles: the intent twist from the latest master pose and twist (mapped
     master twist plus a bounded pose correction; a tracking error past its bound holds the
     slave), through the speed bound and tip-force limiting, then the constrained controller
     (after a fault hold the mapping re-anchors first);
  6. the slave's physics steps and sensors; the tip reading goes into the tip-force filter;
  7. on master-loop cycles: the feedback force from the tip-force estimate; fixtures +
     feedback made passive -> safety (a dead tip sensor brakes the master; no valid sample
     since the last cycle makes the command stale for the watchdog) -> device;
  8. every channel of the tick is written to the trace buffers.
A stalled slave (an injected fault) runs no controller cycle and delivers no sample.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from compliance import FixtureSet
from haptics import Buttons, MasterLoop, PassivityController, SafetyLayer, SimulatedMaster
from teleop.mapping import MappingState, TeleopMapping
from teleop.scene.session import MasterScene
from teleop.session.build import Session
from teleop.session.channels import TELEOP_FRAME
from teleop.session.config import TICK_S, SessionConfig
from teleop.session.pipeline import RobotPipeline
from teleop.session.stopwatch import CONTROLLER, MASTER_LOOP, OPERATOR, PHYSICS, TRACE
from teleop.supervision import Supervisor
from teleop.trace_rows import row_writer

_EYE = np.eye(3)
_NAN3 = np.full(3, math.nan)
_NAN6 = (math.nan,) * 6
_HOLD6 = (0.0,) * 6
_STATE_CODE = {MappingState.CLUTCHED: 0.0, MappingState.ENGAGED: 1.0, MappingState.HELD: 2.0}


class Master:
    """The teleoperation master: the device, its safety layer, passivity and loop, the mapping."""

    def __init__(self, config: SessionConfig, supervisor: Supervisor) -> None:
        teleop = config.teleop
        self.device = SimulatedMaster(teleop.device, teleop.dynamics, TICK_S)
        self.device.enable()
        self.safety = SafetyLayer(teleop.device, teleop.safety, TICK_S, supervisor.log)
        self.passivity = PassivityController(
            teleop.passivity, teleop.device.max_damping, config.master_every * TICK_S
        )
        self.fixtures = teleop.fixtures or FixtureSet([])
        self.loop = MasterLoop(self.device, self.fixtures, self.safety, teleop.kept_updated, self.passivity)
        self.mapping = TeleopMapping(teleop.mapping)


class TeleopPipeline(RobotPipeline):
    def __init__(self, session: Session) -> None:
        config = session.config
        master = Master(config, session.supervisor)
        scaler = config.scaling.build(
            session.speed, session.admission.spring_speed, config.teleop.mapping.scale
        )
        super().__init__(session, scaler, master.device.measured_cp()[0])  # the hand holds the master
        self.device, self.loop, self.mapping = master.device, master.loop, master.mapping
        self.passivity, self.fixtures = master.passivity, master.fixtures
        self.stall = session.config.teleop.updater_stall
        self.pressed = (False, True)  # the device's buttons: clutch, operator present
        self.feedback = np.zeros(3)
        self.command = np.zeros(6)
        self.holding = False  # a fault holds the slave: re-anchor when it clears
        self.fresh = False  # a valid tip sample came since the last master cycle
        self.frame = session.trace.frame(TELEOP_FRAME)
        self.write_master_row, self.master_row_bytes = row_writer(self.frame)  # one call a row
        self.scene = MasterScene(session.trace, session.scene.every, self.fixtures)
        self.fixture_count = len(self.fixtures) if config.teleop.fixtures is not None else 0
        self.channels = self._fixture_channels(session) if self.fixture_count else {}
        # their rows written as the frame's (teleop/trace_rows.py): remaining cycles, enabled
        rings = list(self.channels.values())
        self.write_fixture_rows = [row_writer(ring)[0] for ring in rings]
        self.fixture_row_bytes = rings[0].strides[0] if rings else 0

    def _fixture_channels(self, session: Session) -> dict:
        """Each fixture's remaining cycles and whether it is enabled, a column per fixture."""
        names = list(self.fixtures.names)
        trace = session.trace
        trace.names.update({"fixtures/remaining_cycles": names, "fixtures/enabled": names})
        return {
            entity: trace.channel(entity, len(names))
            for entity in ("fixtures/remaining_cycles", "fixtures/enabled")
        }

    def tick(self, k: int) -> None:
        robot, device, watch = self.robot, self.device, self.watch
        tip_xyz, tip_quaternion = robot.tip_xyz(), robot.tip_quaternion()
        tip, tip_rotation = robot.measured_cp()
        self.inject(k)
        watch.skip()
        master_position, master_rotation = device.measured_cp()
        hand = self.hand(master_position, tip_xyz)
        self.hand_ceiling(k)
        watch.lap(OPERATOR)
        self.clutch(k, master_position, master_rotation, tip, tip_rotation)
        device.step(np.asarray(hand))
        master_position, master_rotation = device.measured_cp()
        master_velocity, master_angular = device.measured_cv()
        desired_position, _ = self.mapping.desired(master_position, master_rotation)
        if k % self.control_every == 0 and not self.schedule.slave_stall:
            self.intend(
                k, master_position, master_rotation, master_velocity, master_angular, tip, tip_rotation
            )
        watch.lap(MASTER_LOOP)
        self.control(k)
        watch.lap(CONTROLLER)
        self.physics()
        watch.lap(PHYSICS)
        if not self.schedule.slave_stall:
            reading = self.slave.tip_force_sensed
            self.scaler.observe(reading)
            self.fresh = self.fresh or math.isfinite(reading[0] + reading[1] + reading[2])
        if k % self.master_every == 0:
            self.master_cycle(k)
        watch.lap(MASTER_LOOP)
        self.record_master(k, master_position, master_rotation, desired_position, tip_xyz)
        self.record(k, hand, tip_xyz, tip_quaternion)
        watch.lap(TRACE)

    def hand(self, master_position: np.ndarray, tip_xyz: tuple[float, float, float]) -> tuple[float, ...]:
        """The hand's wrench on the master, and its clutch and presence buttons. The eye looks
        at the slave's tip, mapped into the master's frame (while clutched, and before the first
        engage, at the master's own position: the correction does not act while clutching)."""
        master_velocity, _ = self.device.measured_cv()
        mapping = self.mapping
        seen = master_position if mapping.state is MappingState.CLUTCHED else mapping.slave_in_master(tip_xyz)
        hand = self.operator.step(master_position, master_velocity, seen)
        buttons = (self.operator.clutch, self.operator.holding)
        if buttons != self.pressed:  # the hand's clutch, and its presence on the handle
            self.device.set_buttons(Buttons(clutch=buttons[0], operator_present=buttons[1]))
            self.pressed = buttons
        return hand

    def max_tracking_error(self) -> float:
        return self.supervisor.max_tracking_error

    def clutch(self, k: int, master_position, master_rotation, tip, tip_rotation) -> None:
        """The mapping's transitions on the device's clutch button, as with a real master."""
        mapping, pressed = self.mapping, self.device.buttons().clutch
        if pressed and mapping.state is not MappingState.CLUTCHED:
            mapping.disengage()
            self.session.trace.event(k, "clutch pressed: slave holds")
        elif not pressed and mapping.state is MappingState.CLUTCHED:
            mapping.engage(master_position, master_rotation, tip, tip_rotation)
            self.session.trace.event(k, "engaged: start poses captured")

    def intend(self, k: int, master_position, master_rotation, velocity, angular, tip, tip_rotation) -> None:
        """The intent twist -> speed bound -> limiting: the controller's tip target."""
        mapping, scaler = self.mapping, self.scaler
        if scaler.status.sensor_fault:  # the slave holds; the tracking bound waits for it
            self.holding = True
            intent = _HOLD6
        else:
            if self.holding and mapping.state is MappingState.ENGAGED:
                mapping.engage(master_position, master_rotation, tip, tip_rotation)  # no jump back
                self.session.trace.event(k, "re-anchored after a fault hold")
            self.holding = False
            intent = mapping.intent(velocity, angular, tip, tip_rotation)
        if self.schedule.non_finite_intent:
            intent = _NAN6
        twist = scaler.command(intent)
        self.supervisor.tracking(k, mapping.state is MappingState.HELD, mapping.position_error)
        self.supervisor.commanded(k, scaler.status)
        self.set_target(twist)

    def master_cycle(self, k: int) -> None:
        """The tip estimate -> feedback -> fixtures, passivity, safety -> device."""
        scaler, status = self.scaler, self.scaler.status
        fresh, self.fresh = self.fresh, False
        if self.schedule.slave_stall:
            self.holding = True  # re-anchor when the slave is back
        else:
            self.feedback = scaler.feedback_force(_EYE)
            self.supervisor.sensed(k, status, self.slave.tip_sensor)
        feedback = _NAN3 if self.schedule.non_finite_feedback else self.feedback
        stall = self.stall
        alive = stall is None or not (stall[0] <= k * TICK_S < stall[1])
        self.command = self.loop.step(k, feedback, alive, fresh, brake=status.sensor_fault)

    def record_master(self, k: int, master_position, master_rotation, desired_position, tip_xyz) -> None:
        """The tick's row of teleoperation's every-tick channels (`channels.TELEOP_FRAME`)."""
        loop, mapping, passivity = self.loop, self.mapping, self.passivity
        row = k % self.rows
        self.write_master_row(
            row * self.master_row_bytes,
            *master_position,
            *loop.command_before_safety,
            *self.command,
            *loop.fixture_wrench,
            *loop.feedback_force,
            passivity.energy,
            passivity.damping,
            float(mapping.engaged),
            _STATE_CODE[mapping.state],
            mapping.position_error,
            mapping.orientation_error,
            *pin.Quaternion(master_rotation).coeffs(),
            *desired_position,
            *mapping.slave_in_master(tip_xyz),
        )
        if not k % self.scene_every:
            self.scene.record(k, row, mapping)
        if self.fixture_count:
            fixtures, at = self.fixtures, row * self.fixture_row_bytes
            remaining, enabled = self.write_fixture_rows
            remaining(at, *[math.nan if f.remaining_cycles is None else f.remaining_cycles for f in fixtures])
            enabled(at, *[fixtures.is_enabled(name) for name in fixtures.names])
