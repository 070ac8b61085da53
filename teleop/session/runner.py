"""The one loop: admission, build, ticks, pacing, progress, the trace on failure, the summary."""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from teleop.admission import Admission, admit, force_loop, loop_period
from teleop.session.build import Parts
from teleop.session.config import TICK_S, SessionConfig, SessionConfigError
from teleop.session.cooperative import CooperativePipeline
from teleop.session.pipeline import STAGES, Pipeline
from teleop.session.teleoperated import TeleopPipeline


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
    parts = Parts(config, trace_path, seed, ticks, admission, None if watched is None else watched.f_max)
    pipeline: Pipeline = (TeleopPipeline if config.teleop is not None else CooperativePipeline)(parts)
    if record is not None:
        record.update(parts.trace.channels)
    tick = 0
    wall_start = time.perf_counter()
    try:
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
        _finish(parts, tick)
    return _summary(parts, pipeline, tick, wall)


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


def _finish(parts: Parts, tick: int) -> None:
    """Constant channels, the episodes' events, the trace file; the PyBullet client closed."""
    limit = parts.config.scaling.limit
    parts.channels["scaling/force_limit"][:tick] = limit.f_max if limit else np.nan  # written once
    for event in parts.supervisor.log.events:
        parts.trace.event(event.tick, event.text, event.level)
    parts.trace.close(tick)
    parts.physics_steps = parts.world.steps
    parts.world.close()


def _summary(parts: Parts, pipeline: Pipeline, tick: int, wall: float) -> dict[str, Any]:
    config, supervisor, membrane = parts.config, parts.supervisor, parts.membrane
    forces = parts.trace.channels["tissue/force"][:tick]
    peak = float(np.sqrt(np.einsum("ij,ij->i", forces, forces)).max()) if tick else 0.0
    limit, watched, margin = config.scaling.limit, supervisor.f_max, parts.admission.gain_margin
    log = supervisor.log
    return {
        "session": config.name,
        "mode": config.mode,
        "simulated_s": round(tick * TICK_S, 6),
        "wall_s": round(wall, 3),
        "realtime_factor": round(tick * TICK_S / wall, 2) if wall > 0 else None,
        "peak_tip_force_n": peak,
        "tip_force_limit_n": limit.f_max if limit else None,
        "max_sensed_force_over_limit": supervisor.max_sensed_force / watched if watched else None,
        "max_tracking_error_m": supervisor.max_tracking_error if config.teleop is not None else None,
        "spring_speed_m_s": parts.admission.spring_speed,
        "force_loop_gain_margin": None if margin is None else round(margin, 3),
        "tears": membrane.tear_events if membrane else 0,
        "peeled_length_m": membrane.peeled_length if membrane else 0.0,
        "controller_failures": pipeline.failures,
        "physics_steps": parts.physics_steps,
        "master_loop_cycles": -(-tick // config.master_every),
        "controller_cycles": -(-tick // config.control_every),
        "faults": log.counts(),
        "safety_events": sum(event.phase == "onset" for event in log.events),
        "safety_violations": supervisor.violations(tick),
        "trace": str(parts.trace.path),
        "split_us": {
            stage: round(total / max(tick, 1) * 1e6, 1)
            for stage, total in zip(STAGES, pipeline.split, strict=True)
        },
    }
