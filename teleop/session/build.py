"""Everything a session is made of, built once from its admitted configuration."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np

from scaling import LimitParams
from scaling.speed_bound import SpeedBound
from sims.freehand_tool import FreehandTool
from sims.operator import ScriptedOperator
from teleop.admission import Admission
from teleop.controller.config import PhantomConstraint
from teleop.fault_schedule import FaultSchedule
from teleop.plot_channels import PATH_OUTPUTS, PlotDerivation, plot_channels
from teleop.scene.session import SessionScene
from teleop.session.anatomy import anatomy_clearance, controller_phantom
from teleop.session.channels import FRAME, FREEHAND_FRAME, frame_layout, series_names
from teleop.session.config import TICK_S, SessionConfig
from teleop.session.derived import ChunkDerivation
from teleop.supervision import Supervisor
from teleop.trace import TraceRecorder
from teleop.trace_derived import PathDistance


def build_session(
    config: SessionConfig,
    trace_path: str | Path,
    *,
    seed: int,
    ticks: int,
    admission: Admission,
    watched: LimitParams | None,
    keep: bool = False,
) -> Session:
    """Everything a run of `ticks` ticks of the admitted `config` is made of, with `seed`;
    `watched`: the tip-force limit the supervisor holds the run to (the file's, also when the
    run is without limiting); `keep`: the trace also keeps every channel of the whole run."""
    limit = None if watched is None else watched.f_max
    return Session(config, trace_path, seed, ticks, admission, limit, keep)


class Session:
    """What every mode of a run is made of: the world and what holds the tool (a robot, or the
    hand: sims/freehand_tool.py), the tissue, the controller and the speed bound (None without a
    robot), the trace and its mode-independent channels, the supervisor and the fault
    schedule. The mode's own parts (the scaler, a master, where the hand holds) are its
    pipeline's. A failure while building leaves a trace with the error event and no PyBullet
    client behind."""

    def __init__(
        self,
        config: SessionConfig,
        trace_path: str | Path,
        seed: int,
        ticks: int,
        admission: Admission,
        watched_limit: float | None,
        keep: bool = False,
    ) -> None:
        """`watched_limit` (N): the limit the supervisor holds the run to (the file's, also when
        the run is without limiting)."""
        self.config, self.seed, self.ticks, self.admission = config, seed, ticks, admission
        sim = config.sim if seed == config.sim.seed else dataclasses.replace(config.sim, seed=seed)
        # first: checks the path (and replaces a stale file)
        self.trace = TraceRecorder(
            trace_path, ticks, TICK_S, session=config.name, chunk_ticks=config.trace_chunk_ticks, keep=keep
        )
        self.supervisor = Supervisor(watched_limit, TICK_S, config.mode)
        self.schedule = FaultSchedule(config.faults, TICK_S)
        self.slave = None
        self.ticks_run = 0  # the ticks run to their end (the runner counts them)
        try:
            self._build(config, sim, seed, admission)
            self._record(config)
        except BaseException as exc:
            self.trace.event(0, f"set-up failed: {type(exc).__name__}: {exc}", "ERROR")
            self.trace.close(0)
            if self.slave is not None:
                self.slave.world.close()
            raise
        self.trace.wait_until_ready()  # the writer's start-up is set-up, not the loop's

    def _record(self, config: SessionConfig) -> None:
        """The trace's channels, their derivations per chunk and the 3D scene (a failure here is
        a set-up failure too, with its event in the trace)."""
        self.trace.names.update(series_names(self.tissues))
        # Without a controller, none of its channels (nor the scaler's twist and factors).
        base = FRAME if self.controller is not None else FREEHAND_FRAME
        colliding = self.slave.phantom_body is not None
        anatomy = self.anatomy is not None
        self.frame = self.trace.frame(
            frame_layout(self.tissues, bool(self.boundaries), colliding, base, anatomy=anatomy)
        )
        self.channels = {"scaling/force_limit": self.trace.channel("scaling/force_limit", 1)}
        # The limit the run is held to (the supervisor's): the file's also in a run without
        # limiting, so that such a run's time above it is measured against the same threshold.
        self.derived = ChunkDerivation(self.trace, self.supervisor.f_max, self.supervisor)
        self.trace.on_chunk(self.derived)
        if self.paths:  # the writer derives the distance to them (too costly for the loop)
            self.trace.writer_channel(PathDistance.of("tip/position", self.paths, PATH_OUTPUTS))
        self.scene = SessionScene(self)  # the 3D scene: its static part goes to the writer now
        self._plot_channels(config)

    def _plot_channels(self, config: SessionConfig) -> None:
        """The layout's plot channels (teleop/plot_channels.py), in a ring of their own, derived
        after the force limit they read."""
        records = tuple(tissue.channel for tissue in self.tissues)
        plots = plot_channels(records, bool(self.boundaries), config.mode == "teleop")
        self.trace.frame(tuple((plot.entity, plot.width) for plot in plots))
        self.trace.names.update({plot.entity: list(plot.names) for plot in plots})
        self.trace.on_chunk(PlotDerivation(plots, self.trace.channels))

    def _task_paths(self, config: SessionConfig, constraints) -> tuple[np.ndarray, ...]:
        """The curves the task's error is measured against: the controller's guided curves,
        except that a curve it took from a registered phantom is measured as the true phantom's
        (the error is against the anatomy, not against what the controller believed). Without
        a guided curve (freehand, or a robot with no path constraint), the true wire the script
        traces: `freehand.wire_offset` outward in freehand mode, else each `trace_path: wire`
        step's offset, so that a study's unguided condition is measured as its guided one."""
        if config.freehand is not None:
            offset = config.freehand.wire_offset
            return () if offset is None else (self._true_wire(offset),)
        if self.registered is None:
            paths = [path for path in (c.path() for c in constraints) if path is not None]
        else:
            paths = []
            for spec in config.controller.constraints:
                if isinstance(spec, PhantomConstraint):
                    if spec.kind == "phantom_wire":  # a boundary has no path (and a costly BVH)
                        paths.append(spec.resolve(self.phantom).path())
                elif spec.path() is not None:
                    paths.append(spec.path())
        if not paths and self.phantom is not None:
            offsets = dict.fromkeys(config.script.steps[i].offset for i in config.script.wire_steps)
            paths = [self._true_wire(offset) for offset in offsets]
        return tuple(paths)

    def _true_wire(self, offset: float) -> np.ndarray:
        """The true phantom's wire `offset` m outward, as a phantom_wire constraint places it."""
        wire = PhantomConstraint("phantom_wire", "wire", {"offset": offset, "tolerance": 0.0}, None)
        return wire.resolve(self.phantom).path()

    def operator_from(self, start: np.ndarray) -> ScriptedOperator:
        """The scripted hand, its script placed at `start` (m): where the hand holds. It sees the
        phantom as registered when the session registers (what the operator knows of it)."""
        config = self.config
        seen = self.phantom if self.registered is None else self.registered.geometry
        # A force protocol's level holds gamma x its tip force at the handle (sims/operator.py).
        gain = config.scaling.admittance.gamma if config.mode == "cooperative" else 0.0
        segments = config.script.place(start, seen)

        def failures() -> float:  # a tear (a tissue's failure) ends the protocol: read when it runs
            return float(sum(tissue.faults for tissue in self.tissues))

        return ScriptedOperator(
            segments, start, config.hand, self.seed, TICK_S, force_gain=gain, failures=failures
        )

    def _build(self, config: SessionConfig, sim, seed: int, admission: Admission) -> None:
        # What holds the tool: the file's robot, or the hand (freehand: no robot).
        hold = None if config.freehand is None else functools.partial(FreehandTool, grip=config.freehand.grip)
        self.slave = sim.build(hold)
        self.robot, self.world = self.slave.robot, self.slave.world
        self.control_dt = TICK_S * config.control_every
        self.phantom = sim.phantom_geometry()  # once, the true one: the physics' and the scene's
        self.registered = sim.known_phantom(self.phantom)  # what the controller knows, if registered
        self.anatomy = anatomy_clearance(sim, self.phantom)  # the tool against the true cavity, or None
        self.tissues = self.slave.tissues  # their forces add on the tip; each records its own channel
        self.physics_steps = 0  # counted when the run ends
        self.controller = self.model = self.speed = None  # no robot: nothing commands the tool
        if config.controller is not None:
            self._build_controller(config, sim)
        constraints = () if self.controller is None else self.controller.constraints
        self.boundaries = tuple(c for c in constraints if c.measures_clearance)
        self.paths = self._task_paths(config, constraints)

    def _build_controller(self, config: SessionConfig, sim) -> None:
        """The robot's controller, its model and the speed bound the scaler holds the tool to."""
        kinematics = self.robot.kinematics()
        known = self.phantom if self.registered is None else self.registered.geometry
        # A task sequence: its phases' constraints, every one built now (teleop/task/), aimed
        # at the registered pad when the session registers.
        self.task = self.task_constraints = None
        if config.task is not None:
            self.task, self.task_constraints = config.task.build(self.registered)
        self.controller = config.controller.build(
            kinematics.model,
            kinematics.tip_frame,
            self.control_dt,
            controller_phantom(sim, known) if config.controller.needs_phantom() else None,
            extra=() if self.task_constraints is None else (self.task_constraints,),
        )
        self.speed = SpeedBound(sim.max_tip_speed, sim.max_tip_angular_speed)
        self.model = kinematics.model  # the pipeline's commanded q is a configuration of this model
