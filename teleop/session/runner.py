"""The one loop: admission, build, ticks, pacing, progress, the trace on failure, the summary."""

from __future__ import annotations

import dataclasses
import math
import signal
import time
from pathlib import Path
from typing import Any

from teleop.admission import Admission, admit, force_loops, loop_period
from teleop.session.build import Session, build_session
from teleop.session.config import TICK_S, SessionConfig, SessionConfigError
from teleop.session.cooperative import CooperativePipeline
from teleop.session.freehand import FreehandPipeline
from teleop.session.interrupt import Interrupt, NoInterrupt, SessionInterruptedError
from teleop.session.pipeline import Pipeline
from teleop.session.stopwatch import TRACE
from teleop.session.summary import summary
from teleop.session.task import TaskPipeline
from teleop.session.teleoperated import TeleopPipeline

# A session mode is a pipeline file: a new mode (freehand, two arms) adds an entry, not a branch.
PIPELINES: dict[str, type[Pipeline]] = {
    "cooperative": CooperativePipeline,
    "teleop": TeleopPipeline,
    "freehand": FreehandPipeline,
    "cooperative_task": TaskPipeline,  # cooperative, with a task sequence of fixtures
}


def run_session(
    config: SessionConfig,
    trace_path: str | Path,
    *,
    seed: int | None = None,
    duration: float | None = None,
    realtime: bool = False,
    progress=None,
    limit: bool = True,
    record: dict | None = None,
    unchecked: bool = False,
    interrupt: Interrupt | NoInterrupt | None = None,
) -> dict[str, Any]:
    """Run a session; returns its summary. The trace is written even if the run raises.

    The configuration is admitted first (`teleop.admission`): one the run could not honour
    raises SessionConfigError before anything starts. `limit=False` runs the same session
    without tip-force limiting (for comparisons); `unchecked=True` runs a configuration the
    admission refuses (to show why it is refused; the command line never does); `record`,
    when given, receives every channel the loop records, for the whole run (entity -> (ticks, k)
    array; the trace keeps a copy for it): not those the trace's writer derives (the path
    distance; read them back with `read_trace`). The trace is written a chunk at a time as the
    run goes. `interrupt` (an entered `Interrupt`): a signal ends the run at the end of its
    tick, the trace is closed with the event "interrupted by SIGxxx", and
    SessionInterruptedError is raised."""
    seed = config.seed if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed: got {seed!r}, expected an integer >= 0")
    if duration is not None and not 0 < duration < math.inf:
        raise ValueError(f"duration: got {duration!r}, expected finite seconds > 0")
    watched = config.limit  # a run without limiting is still held to the file's limit
    if not limit and config.scaling is not None:
        config = dataclasses.replace(config, scaling=dataclasses.replace(config.scaling, limit=None))
    admission = _admission(config, unchecked)
    ticks = round((duration or config.duration) / TICK_S)
    session = build_session(
        config,
        trace_path,
        seed=seed,
        ticks=ticks,
        admission=admission,
        watched=watched,
        keep=record is not None,
    )
    stop = NoInterrupt() if interrupt is None else interrupt
    wall_start = time.perf_counter()
    try:
        pipeline = _start(session)
        _loop(session, pipeline, stop, progress, realtime, wall_start)
    finally:
        wall = time.perf_counter() - wall_start
        _finish(session, session.ticks_run, stop.signum)
        if record is not None:
            record.update(session.trace.kept)
    if stop.signum:
        raise SessionInterruptedError(stop.signum, session.ticks_run)
    return summary(session, pipeline, session.ticks_run, wall)


def _loop(session: Session, pipeline: Pipeline, stop, progress, realtime: bool, wall_start: float) -> None:
    """The ticks, each chunk of the trace sent when full, until the last tick or a signal;
    `session.ticks_run` counts the ticks run to their end (not one whose progress or pacing
    raises)."""
    trace, watch, chunk, ticks = session.trace, pipeline.watch, session.trace.chunk_ticks, session.ticks
    for tick in range(ticks):
        pipeline.tick(tick)
        if not (tick + 1) % chunk:  # a full chunk: to the file, charged to the trace stage
            trace.advance(tick + 1)
            watch.lap(TRACE)
        if stop.signum:
            session.ticks_run = tick + 1
            return
        if progress is not None and tick % 500 == 0:
            progress(tick, ticks)
        if realtime:
            lag = (tick + 1) * TICK_S - (time.perf_counter() - wall_start)
            if lag > 0:
                time.sleep(lag)
        session.ticks_run = tick + 1


def _start(session: Session) -> Pipeline:
    """The mode's pipeline, chosen once, with its own parts (a set-up failure is an event)."""
    try:
        return PIPELINES[session.config.pipeline](session)
    except BaseException as exc:
        session.trace.event(0, f"set-up failed: {type(exc).__name__}: {exc}", "ERROR")
        raise


def _admission(config: SessionConfig, unchecked: bool) -> Admission:
    try:
        return admit(config)
    except SessionConfigError:
        if not unchecked:
            raise
    # Refused, and run anyway: the spring speed admission would choose (the robot's tip speed
    # when no stable one exists), so that only the refused parameter differs.
    limit = config.limit
    speed = None
    if limit is not None:
        speed = (
            limit.spring_speed
            or min(loop.largest_spring_speed(limit.f_spring) for loop in force_loops(config))
            or config.sim.max_tip_speed
        )
        speed = min(speed, config.sim.max_tip_speed)
    return Admission(loop_period(config), speed, None)


def _finish(session: Session, tick: int, signum: int) -> None:
    """The interruption's event (`signum` > 0), the last chunk (its derived channels and the
    episodes' events are added by `session.derived`) and the trace file's end; the PyBullet client
    closed, whatever fails on the way."""
    try:
        if signum:
            session.trace.event(tick, f"interrupted by {signal.Signals(signum).name}", "WARN")
    finally:
        try:
            session.trace.close(tick)
        finally:
            session.physics_steps = session.world.steps
            session.world.close()
