"""The summary of a run: the dict `teleop run --json` prints and studies read."""

from __future__ import annotations

import resource
from typing import Any

from teleop.session.build import Session
from teleop.session.config import TICK_S
from teleop.session.pipeline import Pipeline


def summary(session: Session, pipeline: Pipeline, tick: int, wall: float) -> dict[str, Any]:
    """The figures of a run of `tick` ticks that took `wall` s: what it simulated, the peak true
    tissue force, the limit and how close the sensed force came to it, the faults, the safety
    events and violations, the tissue's own figures, the wall time per stage."""
    config, supervisor, tissue = session.config, session.supervisor, session.tissue
    peak = float(session.derived.peak_force) if tick else 0.0  # over every chunk written
    limit, watched, margin = config.scaling.limit, supervisor.f_max, session.admission.gain_margin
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
        "max_tracking_error_m": pipeline.max_tracking_error(),
        "spring_speed_m_s": session.admission.spring_speed,
        "force_loop_gain_margin": None if margin is None else round(margin, 3),
        "tears": None,  # null unless the tissue can tear or peel: a slab reports none, not 0
        "peeled_length_m": None,
        **(tissue.summary() if tissue is not None else {}),
        # the phantom as the controller knew it (sim.registration): null without a registration
        "registration_fre_m": None,
        "registration_tre_rms_m": None,
        "registration_tre_max_m": None,
        **(session.registered.summary() if session.registered is not None else {}),
        "controller_failures": pipeline.failures,
        "physics_steps": session.physics_steps,
        "master_loop_cycles": -(-tick // config.master_every),
        "controller_cycles": -(-tick // config.control_every),
        "faults": log.counts(),
        # readings clipped at the tip sensor's range (each physics step's), beside its episodes
        "tip_sensor_saturated_readings": session.slave.tip_sensor.saturations,
        "safety_events": sum(event.phase == "onset" for event in log.events),
        "safety_violations": supervisor.violations(tick),
        "trace": str(session.trace.path),
        "split_us": pipeline.watch.per_tick_us(tick),
        # this process's own peak resident memory so far (MB of 2^20 bytes; Linux: KiB)
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
        # the trace's cost off the loop: its writer process (teleop/trace_writer.py)
        "trace_writer": {
            "cpu_s": round(session.trace.writer_cpu_s, 3),
            "peak_rss_mb": round(session.trace.writer_peak_rss_mb, 1),
        },
    }
