"""Everything a session is made of, built once from its admitted configuration."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from compliance import FixtureSet
from haptics import MasterLoop, PassivityController, SafetyLayer, SimulatedMaster
from scaling import LimitParams
from scaling.speed_bound import SpeedBound
from sims.operator import ScriptedOperator
from teleop.admission import Admission
from teleop.fault_schedule import FaultSchedule
from teleop.mapping import TeleopMapping
from teleop.session.channels import TELEOP_FRAME, frame_layout, series_names
from teleop.session.config import TICK_S, SessionConfig
from teleop.supervision import Supervisor
from teleop.trace import TraceRecorder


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


def build_session(
    config: SessionConfig,
    trace_path: str | Path,
    *,
    seed: int,
    ticks: int,
    admission: Admission,
    watched: LimitParams | None,
) -> Session:
    """Everything a run of `ticks` ticks of the admitted `config` is made of, with `seed`;
    `watched`: the tip-force limit the supervisor holds the run to (the file's, also when the
    run is without limiting)."""
    return Session(config, trace_path, seed, ticks, admission, None if watched is None else watched.f_max)


class Session:
    """The world and robot, controller, scaler, operator, trace, supervisor and (teleoperated)
    master of one run. A failure while building leaves a trace with the error event and no
    PyBullet client behind."""

    def __init__(
        self,
        config: SessionConfig,
        trace_path: str | Path,
        seed: int,
        ticks: int,
        admission: Admission,
        watched_limit: float | None,
    ) -> None:
        """`watched_limit` (N): the limit the supervisor holds the run to (the file's, also when
        the run is without limiting)."""
        self.config, self.seed, self.ticks, self.admission = config, seed, ticks, admission
        sim = config.sim if seed == config.sim.seed else dataclasses.replace(config.sim, seed=seed)
        self.trace = TraceRecorder(trace_path, ticks, TICK_S)  # first: checks the path
        self.supervisor = Supervisor(watched_limit, TICK_S, config.mode)
        self.schedule = FaultSchedule(config.faults, TICK_S)
        self.slave = None
        try:
            self._build(config, sim, seed, admission)
        except BaseException as exc:
            self.trace.event(0, f"set-up failed: {type(exc).__name__}: {exc}", "ERROR")
            self.trace.close(0)
            if self.slave is not None:
                self.slave.world.close()
            raise
        self.trace.names.update(self._names())
        self.frame = self.trace.frame(frame_layout(self.tissue, bool(self.boundaries)))
        self.teleop_frame = self.trace.frame(TELEOP_FRAME) if config.teleop is not None else None
        self.channels = {name: self.trace.channel(name, width) for name, width in self._widths().items()}

    def _names(self) -> dict[str, list[str]]:
        teleop = self.config.teleop
        names = series_names(self.tissue)
        if teleop is None or teleop.fixtures is None:
            return names
        fixtures = list(teleop.fixtures.names)
        return {**names, "fixtures/remaining_cycles": fixtures, "fixtures/enabled": fixtures}

    def _widths(self) -> dict[str, int]:
        teleop = self.config.teleop
        widths = {"scaling/force_limit": 1}
        if self.paths:
            widths["task/path_distance"] = 1  # written at the end, from the tip's positions
        count = len(teleop.fixtures) if teleop is not None and teleop.fixtures is not None else 0
        if count:
            widths["fixtures/remaining_cycles"] = widths["fixtures/enabled"] = count
        return widths

    def _build(self, config: SessionConfig, sim, seed: int, admission: Admission) -> None:
        self.slave = sim.build()
        self.robot, self.world = self.slave.robot, self.slave.world
        kinematics = self.robot.kinematics()
        self.control_dt = TICK_S * config.control_every
        self.controller = config.controller.build(
            kinematics.model,
            kinematics.tip_frame,
            self.control_dt,
            sim.phantom_geometry() if config.controller.needs_phantom() else None,
        )
        constraints = self.controller.constraints
        self.boundaries = tuple(c for c in constraints if c.measures_clearance)
        self.paths = tuple(path for path in (c.path() for c in constraints) if path is not None)
        speed = SpeedBound(sim.max_tip_speed, sim.max_tip_angular_speed)
        scale = config.teleop.mapping.scale if config.teleop is not None else 0.2
        self.scaler = config.scaling.build(speed, admission.spring_speed, scale)
        self.master = Master(config, self.supervisor) if config.teleop is not None else None
        start = self.master.device.measured_cp()[0] if self.master is not None else self.robot.tip_point()
        self.operator = ScriptedOperator(config.script.place(start), start, config.hand, seed, TICK_S)
        self.tissue = self.slave.tissue
        self.model = kinematics.model  # the pipeline's commanded q is a configuration of this model
        self.physics_steps = 0  # counted when the run ends
