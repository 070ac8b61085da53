"""Session traces: channels buffered in numpy during the run, written to a rerun .rrd with
`send_columns` (never `rr.log` per tick: 46-62 us a row against 0.2-0.3 us, docs/references.md,
"Libraries"),
with a force-analysis blueprint embedded. `close()` always writes what was recorded, so a
session that raises still leaves a complete, readable trace.

Fixed entity paths for tools that read traces: `tissue/force` (true force on the tissue, N)
and `tip/force_sensed` (the sensor reading, N), on the `sim_time` (duration) and `tick`
(sequence) timelines; `session/name` (static text, when the recorder was given one) names the
session that wrote the trace.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

APPLICATION = "vfteleop"
SESSION_ENTITY = "session/name"


def force_analysis_blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Grid(
            rrb.TimeSeriesView(name="Tissue force [N]", origin="/tissue/force"),
            rrb.TimeSeriesView(name="Tip force sensed [N]", origin="/tip/force_sensed"),
            rrb.TimeSeriesView(name="Tip force filtered [N]", origin="/tip/force_filtered"),
            rrb.TimeSeriesView(name="Hand wrench [N, N m]", origin="/hand/wrench"),
            rrb.TimeSeriesView(name="Peel", origin="/tissue/peel"),
            rrb.TimeSeriesView(name="Contact", origin="/tissue/contact"),
            rrb.TimeSeriesView(name="Controller", origin="/controller"),
            rrb.TextLogView(name="Events", origin="/events"),
            grid_columns=2,
        ),
        collapse_panels=True,
    )


class TraceWriteError(OSError):
    """The trace file cannot be created (its folder cannot be made, it is a folder, no rights)."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path = path
        super().__init__(f"cannot write the trace: {reason}")


class TraceRecorder:
    """Preallocated channels (entity path -> (capacity, width) float array) and events.

    The file is created (empty) by the constructor, so a path that cannot be written fails
    before a session runs rather than after it (TraceWriteError). `session`, the name of the
    session recorded, is written as the static text `session/name` (read_session_name)."""

    def __init__(
        self,
        path: str | Path,
        capacity: int,
        dt: float,
        names: dict[str, list[str]] | None = None,
        session: str | None = None,
    ) -> None:
        if session is not None and (not isinstance(session, str) or not session.strip()):
            raise ValueError(f"trace {path}: session name {session!r}: expected a non-empty string")
        self.path = Path(path)
        self.session = session
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "ab"):
                pass
        except OSError as exc:
            raise TraceWriteError(self.path, exc.strerror or str(exc)) from exc
        self.dt = dt
        self.capacity = capacity
        self.channels: dict[str, np.ndarray] = {}
        self.names = names or {}
        self.events: list[tuple[int, str, str]] = []  # (tick, level, text)
        self.count = 0
        self.closed = False

    def channel(self, entity: str, width: int) -> np.ndarray:
        """The buffer of a channel; write row `tick` each tick."""
        buffer = np.full((self.capacity, width), np.nan)
        self.channels[entity] = buffer
        return buffer

    def frame(self, layout: Sequence[tuple[str, int]]) -> np.ndarray:
        """One buffer (capacity, total width) for channels written together: each channel in
        `layout` (entity, width) is a view of its columns, in order. A loop then writes all of
        them with one row assignment per tick instead of one per channel (about 0.5 us each)."""
        buffer = np.full((self.capacity, sum(width for _, width in layout)), np.nan)
        start = 0
        for entity, width in layout:
            self.channels[entity] = buffer[:, start : start + width]
            start += width
        return buffer

    def event(self, tick: int, text: str, level: str = "INFO") -> None:
        self.events.append((tick, level, text))

    def close(self, ticks: int) -> Path:
        """Write the first `ticks` rows of every channel and the events; finalize the file."""
        if self.closed:
            return self.path
        self.closed = True
        self.count = ticks
        self.path.parent.mkdir(parents=True, exist_ok=True)
        recording = rr.RecordingStream(APPLICATION, recording_id=str(uuid.uuid4()), send_properties=False)
        recording.set_log_time_enabled(False)
        recording.save(self.path, default_blueprint=force_analysis_blueprint())
        if self.session is not None:
            recording.log(SESSION_ENTITY, rr.TextDocument(self.session), static=True)
        index = np.arange(ticks)
        times = [rr.TimeColumn("tick", sequence=index), rr.TimeColumn("sim_time", duration=index * self.dt)]
        for entity, buffer in self.channels.items():
            if entity in self.names:
                recording.log(entity, rr.SeriesLines(names=self.names[entity]), static=True)
            if ticks:
                recording.send_columns(
                    entity,
                    indexes=times,
                    columns=rr.Scalars.columns(scalars=np.ascontiguousarray(buffer[:ticks])),
                )
        for tick, level, text in self.events:
            recording.set_time("tick", sequence=tick)
            recording.set_time("sim_time", duration=tick * self.dt)
            recording.log("events", rr.TextLog(text, level=level))
        recording.flush()
        recording.disconnect()
        return self.path


class TraceReadError(ValueError):
    """A file that rerun cannot decode as a recording (not an .rrd, or cut short)."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path = path
        super().__init__(reason)


def _chunks(path: str | Path) -> Iterator:
    """The chunks of a recording; rerun's decoding errors become TraceReadError."""
    path = Path(path)
    try:
        yield from RrdReader(path).stream()
    except RuntimeError as exc:  # what rerun's reader raises for undecodable data
        raise TraceReadError(path, str(exc)) from exc


def read_trace(path: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every scalar channel of a trace: entity path (no leading '/') -> (ticks, values (N, k))."""
    parts: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for chunk in _chunks(path):
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if "Scalars:scalars" not in batch.schema.names or "tick" not in batch.schema.names:
            continue
        ticks = batch.column("tick").cast(pa.int64()).to_numpy()
        column = batch.column("Scalars:scalars")
        width = len(column[0]) if len(column) else 0
        values = column.flatten().to_numpy(zero_copy_only=False).reshape(-1, width)
        parts.setdefault(chunk.entity_path.lstrip("/"), []).append((ticks, values))
    result = {}
    for entity, pieces in parts.items():
        ticks = np.concatenate([p[0] for p in pieces])
        values = np.concatenate([p[1] for p in pieces])
        order = np.argsort(ticks, kind="stable")
        result[entity] = (ticks[order], values[order])
    return result


def read_events(path: str | Path) -> list[tuple[int, str]]:
    events = []
    for chunk in _chunks(path):
        if chunk.entity_path != "/events" or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        ticks = batch.column("tick").cast(pa.int64()).to_numpy()
        texts = batch.column("TextLog:text").to_pylist()
        events.extend(
            (int(t), text[0] if isinstance(text, list) else text)
            for t, text in zip(ticks, texts, strict=True)
        )
    return sorted(events)


def read_session_name(path: str | Path) -> str | None:
    """The session name a trace records (`session/name`); None for a trace written without one."""
    for chunk in _chunks(path):
        if chunk.entity_path != f"/{SESSION_ENTITY}" or not chunk.is_static:
            continue
        texts = chunk.to_record_batch().column("TextDocument:text").to_pylist()
        if texts:
            return texts[-1][0] if isinstance(texts[-1], list) else texts[-1]
    return None
