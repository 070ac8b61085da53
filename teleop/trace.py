"""Session traces: channels buffered in numpy rings during the run and written to a rerun .rrd
in chunks as it goes, with `send_columns` (never `rr.log` per tick: 46-62 us a row against
0.2-0.3 us, docs/references.md, "Libraries"), with a force-analysis blueprint embedded. A chunk
(0.25 s of a session) is in the file at the latest when the next one is sent, so a session that
raises, is interrupted or is killed leaves its chunks readable; `close()` writes the last one and
waits for the file, with its footer.

Fixed entity paths for tools that read traces: `tissue/force` (true force on the tissue, N)
and `tip/force_sensed` (the sensor reading, N), on the `sim_time` (duration) and `tick`
(sequence) timelines; `session/name` (static text, when the recorder was given one) names the
session that wrote the trace. The readers recover the complete chunks of a file cut short
(`read_trace(...).cut`).
"""

from __future__ import annotations

import tempfile
import uuid
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import Chunk, RrdReader

from teleop.trace_file import STREAM_HEADER, complete_prefix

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


_SCALARS = next(iter(rr.Scalars.columns(scalars=np.zeros((1, 1))))).component_descriptor()
_INDEX = {"rerun:kind": "index"}
_TICK = pa.field("tick", pa.int64(), metadata={**_INDEX, "rerun:index_name": "tick"})
_SIM_TIME = pa.field("sim_time", pa.duration("ns"), metadata={**_INDEX, "rerun:index_name": "sim_time"})


def _scalars_field(entity: str) -> pa.Field:
    """The arrow field of a channel's `Scalars:scalars` column, as `rr.Scalars.columns` tags it."""
    metadata = {
        "rerun:kind": "data",
        "rerun:entity_path": f"/{entity}",
        "rerun:archetype": _SCALARS.archetype,
        "rerun:component": _SCALARS.component,
        "rerun:component_type": _SCALARS.component_type,
    }
    return pa.field(f"/{entity}:{_SCALARS.component}", pa.list_(pa.float64()), metadata=metadata)


class TraceRecorder:
    """Channels (entity path -> (chunk_ticks, width) float array) written as rings, and events.

    The rows of tick k go to row `k % chunk_ticks`; the runner calls `advance(k + 1)` after
    each tick, and each full chunk (and the last one, in `close`) is sent with `send_columns`
    and flushed to the file: memory does not grow with the run, and a run killed at any time
    leaves every chunk sent before the last one readable (that one too, unless the kill came
    within the millisecond or so rerun's writer takes to write it). Callbacks given to `on_chunk` fill derived
    channels of a chunk before it is sent. `keep=True` also keeps a copy of every channel for
    the whole run (`kept`: entity -> (capacity, width) array, NaN past the ticks run) for tests.

    The constructor replaces any file at `path` (a stale trace is never read as this run's) and
    fails before a session runs if it cannot be written (TraceWriteError). `session`, the name of
    the session recorded, is written as the static text `session/name` (read_session_name)."""

    def __init__(
        self,
        path: str | Path,
        capacity: int,
        dt: float,
        names: dict[str, list[str]] | None = None,
        session: str | None = None,
        chunk_ticks: int | None = None,
        keep: bool = False,
    ) -> None:
        """`capacity`: the ticks of the run; `dt` (s): the tick; `chunk_ticks`: the ticks of a
        chunk (default: the whole run, one chunk)."""
        if session is not None and (not isinstance(session, str) or not session.strip()):
            raise ValueError(f"trace {path}: session name {session!r}: expected a non-empty string")
        if chunk_ticks is not None and (
            isinstance(chunk_ticks, bool) or not isinstance(chunk_ticks, int) or chunk_ticks < 1
        ):
            raise ValueError(f"trace {path}: chunk_ticks {chunk_ticks!r}: expected an integer >= 1")
        self.path = Path(path)
        self.session = session
        self.dt, self.capacity = dt, capacity
        self.chunk_ticks = chunk_ticks or max(capacity, 1)
        self.channels: dict[str, np.ndarray] = {}
        self.kept: dict[str, np.ndarray] | None = {} if keep else None
        self.names = names or {}
        self.events: list[tuple[int, str, str]] = []  # (tick, level, text)
        self.count = 0  # the ticks written to the file
        self.closed = False
        self._buffers: list[np.ndarray] = []  # the rings, reset to NaN once sent
        self._derive: list[Callable[[int], None]] = []
        self._named: set[str] = set()
        self._events_sent = 0
        self._offsets: dict[int, pa.Array] = {}  # the list offsets of a chunk's rows, by width
        self._schema: tuple | None = None  # ((rows, *entities), the batch's schema)
        self.recording = self._open()

    def _open(self) -> rr.RecordingStream:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "wb"):  # replaces a stale file now, not when the first chunk comes
                pass
        except OSError as exc:
            raise TraceWriteError(self.path, exc.strerror or str(exc)) from exc
        recording = rr.RecordingStream(APPLICATION, recording_id=str(uuid.uuid4()), send_properties=False)
        recording.set_log_time_enabled(False)
        recording.save(self.path, default_blueprint=force_analysis_blueprint())
        if self.session is not None:
            recording.log(SESSION_ENTITY, rr.TextDocument(self.session), static=True)
        return recording

    def channel(self, entity: str, width: int) -> np.ndarray:
        """The ring of a channel; write row `tick % chunk_ticks` each tick."""
        buffer = np.full((self.chunk_ticks, width), np.nan)
        self._add(entity, buffer)
        self._buffers.append(buffer)
        return buffer

    def frame(self, layout: Sequence[tuple[str, int]]) -> np.ndarray:
        """One ring (chunk_ticks, total width) for channels written together: each channel in
        `layout` (entity, width) is a view of its columns, in order. A loop then writes all of
        them with one row assignment per tick instead of one per channel (about 0.5 us each)."""
        buffer = np.full((self.chunk_ticks, sum(width for _, width in layout)), np.nan)
        start = 0
        for entity, width in layout:
            self._add(entity, buffer[:, start : start + width])
            start += width
        self._buffers.append(buffer)
        return buffer

    def _add(self, entity: str, ring: np.ndarray) -> None:
        self.channels[entity] = ring
        if self.kept is not None:
            self.kept[entity] = np.full((self.capacity, ring.shape[1]), np.nan)

    def on_chunk(self, derive: Callable[[int], None]) -> None:
        """`derive(rows)` fills derived channels' first `rows` rows of the ring before a chunk
        is sent (the chunk's ticks are `count .. count + rows - 1`)."""
        self._derive.append(derive)

    def event(self, tick: int, text: str, level: str = "INFO") -> None:
        self.events.append((tick, level, text))

    def advance(self, ticks: int) -> None:
        """`ticks` ticks have been written: a full chunk is sent."""
        if ticks - self.count >= self.chunk_ticks:
            self._send(ticks)

    def _send(self, ticks: int) -> None:
        """The rows of ticks `count .. ticks - 1` and the events logged since the last chunk.
        rerun's writer thread puts them in the file while the loop goes on: waiting for it here
        (about 1 ms a chunk, 4 us a tick) is what the wait for the previous chunk, done by now,
        replaces. So every chunk but the one just sent is surely in the file; `close` waits."""
        ticks = min(ticks, self.count + self.chunk_ticks)  # a ring holds one chunk
        rows, start, recording = ticks - self.count, self.count, self.recording
        recording.flush()  # the previous chunk: in the file when this returns
        for derive in self._derive:
            derive(rows)
        for entity in self.names.keys() - self._named:
            if entity in self.channels:
                recording.log(entity, rr.SeriesLines(names=self.names[entity]), static=True)
                self._named.add(entity)
        if rows > 0:
            recording.send_chunks(Chunk.from_record_batch(self._batch(start, ticks)))
        for tick, level, text in self.events[self._events_sent :]:
            recording.set_time("tick", sequence=tick)
            recording.set_time("sim_time", duration=tick * self.dt)
            recording.log("events", rr.TextLog(text, level=level))
        self._events_sent = len(self.events)
        recording.flush(timeout_sec=0.0)  # start writing this chunk now, without waiting
        self.count = ticks
        for buffer in self._buffers:
            buffer.fill(np.nan)  # a row a tick does not write stays NaN, as in one long buffer

    def _batch(self, start: int, ticks: int) -> pa.RecordBatch:
        """Every channel's rows of ticks `start .. ticks - 1` in one arrow batch, a column each
        (rerun splits it into a chunk per entity): one call into rerun a chunk instead of one a
        channel (about 50 us each). The times are those `rr.TimeColumn` makes."""
        rows, index = ticks - start, np.arange(start, ticks)
        key = (rows, *self.channels)
        if self._schema is None or self._schema[0] != key:
            fields = [_TICK, _SIM_TIME, *(_scalars_field(entity) for entity in self.channels)]
            self._schema = (key, pa.schema(fields))
        sim_time = ((index * self.dt) * 1e9).astype("timedelta64[ns]")
        columns = [pa.array(index), pa.array(sim_time, pa.duration("ns"))]
        offsets = self._offsets
        for entity, ring in self.channels.items():
            width = ring.shape[1]
            if width not in offsets or len(offsets[width]) != rows + 1:
                offsets[width] = pa.array(np.arange(rows + 1, dtype=np.int32) * width)
            values = pa.array(ring[:rows].flatten())  # a copy: the ring is reused once sent
            columns.append(pa.ListArray.from_arrays(offsets[width], values))
            if self.kept is not None:
                self.kept[entity][start:ticks] = ring[:rows]
        return pa.RecordBatch.from_arrays(columns, schema=self._schema[1])

    def close(self, ticks: int) -> Path:
        """Write the rows not yet sent (up to `ticks`) and the events; finalize the file."""
        if self.closed:
            return self.path
        self.closed = True
        try:
            self._send(max(ticks, self.count))
        finally:
            self.recording.flush()
            self.recording.disconnect()
        return self.path


class TraceReadError(ValueError):
    """A file that rerun cannot decode as a recording (not an .rrd, or cut short)."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path = path
        super().__init__(reason)


class TraceChannels(dict):
    """Entity path -> (ticks, values (N, k)); `cut`: the file was cut short (the run that wrote it
    was killed, or the file truncated): these are the channels of its complete chunks."""

    cut: bool = False


def _chunks(path: str | Path) -> tuple[list, bool]:
    """The chunks of a recording and whether it was cut short (then: those of its complete
    messages); a file with none, or that rerun cannot decode, raises TraceReadError."""
    path = Path(path)
    prefix = complete_prefix(path)
    try:
        return _read(path), not prefix.finished
    except (RuntimeError, ValueError) as exc:  # rerun: undecodable data, no recording in it
        if prefix.finished or prefix.end <= STREAM_HEADER:
            raise TraceReadError(path, str(exc)) from exc
        error = exc
    with tempfile.TemporaryDirectory() as folder:
        complete = Path(folder) / path.name
        with open(path, "rb") as source:
            complete.write_bytes(source.read(prefix.end))
        try:
            return _read(complete), True
        except (RuntimeError, ValueError):
            raise TraceReadError(path, str(error)) from error


def _read(path: Path) -> list:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "RRD file has no footer")  # a cut file: reported as cut
        return list(RrdReader(path).stream())


def read_trace(path: str | Path) -> TraceChannels:
    """Every scalar channel of a trace: entity path (no leading '/') -> (ticks, values (N, k)),
    the chunks of a channel concatenated in tick order; `.cut` says the file was cut short."""
    parts: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    chunks, cut = _chunks(path)
    for chunk in chunks:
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
    result = TraceChannels()
    result.cut = cut
    for entity, pieces in parts.items():
        ticks = np.concatenate([p[0] for p in pieces])
        values = np.concatenate([p[1] for p in pieces])
        order = np.argsort(ticks, kind="stable")
        result[entity] = (ticks[order], values[order])
    return result


def read_events(path: str | Path) -> list[tuple[int, str]]:
    events = []
    for chunk in _chunks(path)[0]:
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
    for chunk in _chunks(path)[0]:
        if chunk.entity_path != f"/{SESSION_ENTITY}" or not chunk.is_static:
            continue
        texts = chunk.to_record_batch().column("TextDocument:text").to_pylist()
        if texts:
            return texts[-1][0] if isinstance(texts[-1], list) else texts[-1]
    return None
