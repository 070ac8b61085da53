"""The summary of a run: the dict `teleop run --json` prints and studies read."""

from __future__ import annotations

import resource
from typing import Any

from teleop.session.build import Session
from teleop.session.config import TICK_S
from teleop.session.pipeline import Pipeline
from teleop.task.sequence import task_figures


def summary(session: Session, pipeline: Pipeline, tick: int, wall: float) -> dict[str, Any]:
    """The figures of a run of `tick` ticks that took `wall` s: what it simulated, the peak true
    tip force (the tissues' and a colliding phantom's on the tip bead), the limit and how close
    the sensed force came to it, the faults, the safety
    events and violations, the tissue's own figures, the wall time per stage."""
    config, supervisor = session.config, session.supervisor
    peak = float(session.derived.peak_force) if tick else 0.0  # over every chunk written
    if session.slave.phantom_body is not None:  # a wall on the tip bead is a tip force too
        peak = max(peak, session.slave.phantom_peak[0])
    limit, watched, margin = config.limit, supervisor.f_max, session.admission.gain_margin
    robot = session.controller is not None  # freehand: no master loop, no controller (null)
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
        **tissue_figures(session.tissues),
        # a task sequence's final phase and whether it is the last (null: no task; teleop/task/)
        **task_figures(getattr(session, "task", None)),
        # the largest contact force of a phantom in the physics on the tip bead (which the tip
        # sensor measures) and on the shaft and handle (the handle sensor's only); null: none
        **_phantom_figures(session.slave, pipeline),
        # the phantom as the controller knew it (sim.registration): null without a registration
        "registration_fre_m": None,
        "registration_tre_rms_m": None,
        "registration_tre_max_m": None,
        **(session.registered.summary() if session.registered is not None else {}),
        # the hand (sims/operator.py): its subject, and the ticks and runs its force ceiling bound
        "operator_subject": config.subject,
        "hand_force_ceiling_n": config.hand.force_ceiling,
        "hand_ceiling_ticks": pipeline.operator.ceiling_ticks,
        "hand_ceiling_episodes": pipeline.operator.ceiling_episodes,
        "controller_failures": pipeline.failures,
        "physics_steps": session.physics_steps,
        "master_loop_cycles": -(-tick // config.master_every) if robot else None,
        "controller_cycles": -(-tick // config.control_every) if robot else None,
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


def tissue_figures(tissues) -> dict[str, Any]:
    """Each tissue's own figures (a named one's prefixed `<name>_`), and `tears`: every tissue's
    that can tear, added (null unless one can tear or peel: a slab reports none, not 0), with
    `peeled_length_m` the unnamed membrane's (null without one)."""
    figures: dict[str, Any] = {"tears": None, "peeled_length_m": None}
    tears = None
    for tissue in tissues:
        own = tissue.summary()
        if "tears" in own:
            tears = (tears or 0) + own["tears"]
        figures.update(tissue.named_summary())
    figures["tears"] = tears
    return figures


def _phantom_figures(slave, pipeline: Pipeline) -> dict[str, float | None]:
    """The colliding phantom's largest contact forces (N) and its contact episodes (events)."""
    if slave.phantom_body is None:
        return {"phantom_peak_tip_force_n": None, "phantom_peak_tool_force_n": None, "phantom_contacts": None}
    on_tip, on_rest = slave.phantom_peak
    return {
        "phantom_peak_tip_force_n": on_tip,
        "phantom_peak_tool_force_n": on_rest,
        "phantom_contacts": pipeline.phantom_contacts,
    }
