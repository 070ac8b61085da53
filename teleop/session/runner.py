"""The one loop: admission, build, ticks, pacing, progress, the trace on failure, the summary."""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from core.polyline import distance_to_polyline
from teleop.admission import Admission, admit, force_loop, loop_period
from teleop.session.build import Session, build_session
from teleop.session.config import TICK_S, SessionConfig, SessionConfigError
from teleop.session.cooperative import CooperativePipeline
from teleop.session.pipeline import Pipeline
from teleop.session.summary import summary
from teleop.session.teleoperated import TeleopPipeline

# A session mode is a pipeline file: a new mode (freehand, two arms) adds an entry, not a branch.
PIPELINES: dict[str, type[Pipeline]] = {"cooperative": CooperativePipeline, "teleop": TeleopPipeline}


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
) -> dict[str, Any]:
    """Run a session; returns its summary. The trace is written even if the run raises.

    The configuration is admitted first (`teleop.admission`): one the run could not honour
    raises SessionConfigError before anything starts. `limit=False` runs the same session
    without tip-force limiting (for comparisons); `unchecked=True` runs a configuration the
    admission refuses (to show why it is refused; the command line never does); `record`,
    when given, receives the in-memory channels (entity -> (ticks, k) array)."""
    seed = config.seed if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed: got {seed!r}, expected an integer >= 0")
    if duration is not None and not 0 < duration < math.inf:
        raise ValueError(f"duration: got {duration!r}, expected finite seconds > 0")
    watched = config.scaling.limit  # a run without limiting is still held to the file's limit
    if not limit:
        config = dataclasses.replace(config, scaling=dataclasses.replace(config.scaling, limit=None))
    admission = _admission(config, unchecked)
    ticks = round((duration or config.duration) / TICK_S)
    session = build_session(config, trace_path, seed=seed, ticks=ticks, admission=admission, watched=watched)
    tick = 0
    wall_start = time.perf_counter()
    try:
        pipeline = _start(session)
        if record is not None:
            record.update(session.trace.channels)
        for tick in range(ticks):
            pipeline.tick(tick)
            if progress is not None and tick % 500 == 0:
                progress(tick, ticks)
            if realtime:
                lag = (tick + 1) * TICK_S - (time.perf_counter() - wall_start)
                if lag > 0:
                    time.sleep(lag)
        tick = ticks
    finally:
        wall = time.perf_counter() - wall_start
        _finish(session, tick)
    return summary(session, pipeline, tick, wall)


def _start(session: Session) -> Pipeline:
    """The mode's pipeline, chosen once, with its own parts (a set-up failure is an event)."""
    try:
        return PIPELINES[session.config.mode](session)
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
    limit = config.scaling.limit
    speed = None
    if limit is not None:
        speed = (
            limit.spring_speed
            or force_loop(config).largest_spring_speed(limit.f_spring)
            or config.sim.max_tip_speed
        )
        speed = min(speed, config.sim.max_tip_speed)
    return Admission(loop_period(config), speed, None)


def _finish(session: Session, tick: int) -> None:
    """Constant and derived channels, the episodes' events, the trace file; the PyBullet client
    closed, whatever fails on the way."""
    try:
        limit = session.config.scaling.limit
        session.channels["scaling/force_limit"][:tick] = limit.f_max if limit else np.nan  # written once
        if session.paths:  # the tip's distance to the nearest guided path, from its positions
            tips = session.trace.channels["tip/position"][:tick]
            distances = np.min([distance_to_polyline(tips, path) for path in session.paths], axis=0)
            session.channels["task/path_distance"][:tick, 0] = distances
        for event in session.supervisor.log.events:
            session.trace.event(event.tick, event.text, event.level)
    finally:
        try:
            session.trace.close(tick)
        finally:
            session.physics_steps = session.world.steps
            session.world.close()
