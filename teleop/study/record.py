"""A finished trial as the metrics read it: its recorded channels, its run summary, its events
and its resolved session config (teleop/study/metrics.py)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from teleop.session.config import TICK_S, SessionConfig
from teleop.trace import TraceChannels, read_events, read_trace


@dataclass(frozen=True)
class TrialRecord:
    """`channels`: `read_trace` of the trial's trace (entity -> (ticks, values (N, k)));
    `summary`: `run_session`'s summary; `events`: `read_events` of the trace ((tick, text));
    `config`: the trial's resolved session config (its script names the segments that
    `operator/segment` indexes); `tick_s` (s): the session's tick."""

    channels: TraceChannels
    summary: Mapping[str, Any]
    events: tuple[tuple[int, str], ...]
    config: SessionConfig
    tick_s: float = TICK_S

    def __post_init__(self) -> None:
        if not isinstance(self.tick_s, float | int) or not self.tick_s > 0.0:
            raise ValueError(f"TrialRecord: tick_s {self.tick_s!r}: expected seconds > 0")
        if not isinstance(self.channels, Mapping):
            raise ValueError(f"TrialRecord: channels {type(self.channels).__name__}: expected a mapping")
        object.__setattr__(self, "events", tuple(self.events))

    @classmethod
    def read(
        cls, trace: str | Path, summary: Mapping[str, Any], config: SessionConfig, tick_s: float = TICK_S
    ) -> TrialRecord:
        """The record of a trial whose trace is at `trace`."""
        return cls(read_trace(trace), summary, tuple(read_events(trace)), config, tick_s)

    @property
    def segment_kinds(self) -> tuple[str, ...]:
        """The written kind of each script segment (`hold`, `trace_path`, ...), in order."""
        return tuple(self.config.script.segment_kinds)
