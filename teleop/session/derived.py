"""What each trace chunk adds before it is sent: the force limit's channel, the supervisor's
events, the run's peak tissue force (the summary's, from the rings it saw). The tip's distance
to a guided path is the writer's (teleop/trace_derived.py)."""

from __future__ import annotations

import numpy as np

from teleop.supervision import Supervisor
from teleop.trace import TraceRecorder


class ChunkDerivation:
    """`scaling/force_limit` (N, constant: the limit the run is held to, also in a run without
    limiting; NaN without one) per chunk; the
    supervisor's new events; `peak_force` (N): the largest tissue force so far."""

    def __init__(self, trace: TraceRecorder, f_max: float | None, supervisor: Supervisor) -> None:
        self.trace, self.supervisor = trace, supervisor
        self.f_max = np.nan if f_max is None else f_max
        self.peak_force = 0.0
        self.events_seen = 0
        self.rows_seen = 0

    def __call__(self, rows: int) -> None:
        channels = self.trace.channels
        channels["scaling/force_limit"][:rows] = self.f_max
        if rows:
            forces = channels["tissue/force"][:rows]
            chunk_peak = np.sqrt(np.einsum("ij,ij->i", forces, forces)).max()
            # np.max, not max(): a NaN force makes the peak NaN, as over one whole-run buffer
            self.peak_force = chunk_peak if not self.rows_seen else np.max([self.peak_force, chunk_peak])
            self.rows_seen += rows
        events = self.supervisor.log.events
        for event in events[self.events_seen :]:
            self.trace.event(event.tick, event.text, event.level)
        self.events_seen = len(events)
