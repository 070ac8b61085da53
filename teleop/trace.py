"""Session traces: channels buffered in numpy rings during the run and written to a rerun .rrd
in chunks as it goes, columnar (never `rr.log` per tick: 46-62 us a row against 0.2-0.3 us,
docs/references.md, "Libraries"), with a force-analysis blueprint embedded. A chunk (0.25 s of a
session) is encoded and written by a process of its own (teleop/trace_writer.py) a few
milliseconds after its last tick, so a session that raises, is interrupted or is killed leaves
its chunks readable; `close()` writes the last one and waits for the writer to close the file
(with rerun's footer for a run of at most FOOTER_MAX_WRITES chunks; `session/closed` in every one).

Fixed entity paths for tools that read traces: `tissue/force` (true force on the tissue, N)
and `tip/force_sensed` (the sensor reading, N), on the `sim_time` (duration) and `tick`
(sequence) timelines; `session/name` (static text, when the recorder was given one) names the
session that wrote the trace. The readers recover the complete chunks of a file cut short
(`read_trace(...).cut`). The 3D scene lives under `world/` (docs/traces.md, "Scene").
"""

from __future__ import annotations

import tempfile
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader

from teleop.trace_file import STREAM_HEADER, complete_prefix
from teleop.trace_process import WriterFailedError, start_writer
from teleop.trace_writer import CLOSED_ENTITY, SESSION_ENTITY, Column

# A run of at most this many chunks ends its file with a footer (rerun's manifest of every
# chunk, kept in the writer's memory until the end: with the 3D scene and the plot channels,
# about 0.4 MB a simulated second of the peel); a longer one does without, so that the
# writer's memory stays bounded too (docs/traces.md, "Memory").
FOOTER_MAX_WRITES = 240


class TraceWriteError(OSError):
    """The trace file cannot be created (its folder cannot be made, it is a folder, no rights)."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path = path
        super().__init__(f"cannot write the trace: {reason}")


class TraceRecorder:
    """Channels (entity path -> (chunk_ticks, width) float array) written as rings, and events.

    The rows of tick k go to row `k % chunk_ticks`; the runner calls `advance(k + 1)` after
    each tick, and each full chunk (and the last one, in `close`) is written to the writer
    process's pipe, which encodes it and flushes it to the file: memory does not grow with the
    run (the rings and the pipe hold a chunk each), and a run killed at any time, SIGKILL
    included, leaves every chunk it sent (the writer reads the pipe to its end and closes the
    file). Callbacks given to `on_chunk` fill derived channels of a chunk before
    it is sent. `keep=True` also keeps a copy of every channel written every tick for
    the whole run (`kept`: entity -> (capacity, width) array, NaN past the ticks run) for tests.
    `scene` adds the 3D scene (teleop/scene/), fed by those channels and by channels at its rate.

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
        self._every: list[int] = []  # each ring's rate: a row every `every` ticks
        self._scene: list = []  # the scene's time-varying entities (teleop.scene.moving.Moving)
        self._derive: list[Callable[[int], None]] = []
        self._writer_derived: list = []  # derivations the writer runs (teleop.trace_derived)
        self._named: set[str] = set()
        self._events_sent = 0
        self._columns: list[Column] = []  # where each channel lives in the rings
        self.writer_cpu_s = 0.0  # the writer's CPU time (s), once closed
        self.writer_peak_rss_mb = 0.0  # and its peak resident memory (MB)
        self._open()
        self.footer = -(-max(capacity, 1) // self.chunk_ticks) <= FOOTER_MAX_WRITES
        # the writer starts the file while the run is built (in this process in a study's trial)
        self.writer = start_writer(self.path, session, dt, footer=self.footer)
        self._laid_out = False

    def _open(self) -> None:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "wb"):  # replaces a stale file now, not when the first chunk comes
                pass
        except OSError as exc:
            raise TraceWriteError(self.path, exc.strerror or str(exc)) from exc

    def channel(self, entity: str, width: int, every: int = 1) -> np.ndarray:
        """The ring of a channel; write row `tick % chunk_ticks` each tick. A channel at the
        scene's rate (`every` > 1 ticks, a divisor of the chunk) has `chunk_ticks // every`
        rows: write row `(tick % chunk_ticks) // every` on the ticks that `every` divides. It
        feeds the 3D scene only (`scene`): the file's Scalars all have a row every tick."""
        if isinstance(every, bool) or not isinstance(every, int) or every < 1 or self.chunk_ticks % every:
            raise ValueError(
                f"trace channel {entity!r}: every {every!r}: expected a divisor of the chunk's"
                f" {self.chunk_ticks} ticks"
            )
        buffer = np.full((self.chunk_ticks // every, width), np.nan)
        self._buffers.append(buffer)
        self._every.append(every)
        self._add(entity, buffer, 0)
        return buffer

    def frame(self, layout: Sequence[tuple[str, int]]) -> np.ndarray:
        """One ring (chunk_ticks, total width) for channels written together: each channel in
        `layout` (entity, width) is a view of its columns, in order. A loop then writes all of
        them with one row assignment per tick instead of one per channel (about 0.5 us each)."""
        buffer = np.full((self.chunk_ticks, sum(width for _, width in layout)), np.nan)
        self._buffers.append(buffer)
        self._every.append(1)
        start = 0
        for entity, width in layout:
            self._add(entity, buffer, start, width)
            start += width
        return buffer

    def _add(self, entity: str, buffer: np.ndarray, start: int, width: int | None = None) -> None:
        if self._laid_out:
            raise RuntimeError(f"trace channel {entity!r}: added after the first chunk was written")
        if entity in self.derived_entities:
            raise ValueError(f"trace channel {entity!r}: already a channel the writer derives")
        width = buffer.shape[1] if width is None else width
        ring = buffer[:, start : start + width]
        self.channels[entity] = ring
        self._columns.append(Column(entity, len(self._buffers) - 1, start, width))
        if self.kept is not None and self._every[-1] == 1:  # the file's channels (Scalars)
            self.kept[entity] = np.full((self.capacity, ring.shape[1]), np.nan)

    def scene(self, static: bytes | None, moving: Sequence = ()) -> None:
        """The 3D scene (teleop/scene/): `static`, an arrow IPC stream of its static entities,
        goes to the writer now (encoded once, as the session is set up); `moving`, its
        time-varying entities (`teleop.scene.moving.Moving`), each read from channels at its
        rate, go with the layout. Before the first chunk."""
        if self._laid_out:
            raise RuntimeError("trace scene: declared after the first chunk was written")
        known = dict(
            zip((c.entity for c in self._columns), (self._every[c.ring] for c in self._columns), strict=True)
        )
        for entity in moving:
            for source in entity.sources:
                if source not in known or entity.every % known[source]:
                    raise ValueError(
                        f"trace scene {entity.entity!r}: source {source!r}: expected a channel"
                        f" whose rate divides {entity.every} ticks"
                    )
        if static:
            self.writer.arrow(static)
        self._scene.extend(moving)

    def on_chunk(self, derive: Callable[[int], None]) -> None:
        """`derive(rows)` fills derived channels' first `rows` rows of the ring before a chunk
        is sent (the chunk's ticks are `count .. count + rows - 1`)."""
        self._derive.append(derive)

    def writer_channel(self, derivation) -> None:
        """Channels the writer process derives from the rows it is sent (`teleop.trace_derived`:
        a derivation too costly for the loop). Its sources are channels written every tick; its
        entities are in the file, not in the rings nor in `kept`. Before the first chunk."""
        if self._laid_out:
            raise RuntimeError("trace writer channel: declared after the first chunk was written")
        rates = {c.entity: self._every[c.ring] for c in self._columns}
        for source in derivation.sources:
            if rates.get(source) != 1:
                raise ValueError(f"trace writer channel: source {source!r}: expected a channel of every tick")
        for output in derivation.outputs:
            if output.entity in self.channels or output.entity in self.derived_entities:
                raise ValueError(f"trace writer channel {output.entity!r}: already a channel")
        self._writer_derived.append(derivation)
        self.names.update({output.entity: list(output.names) for output in derivation.outputs})

    @property
    def derived_entities(self) -> set[str]:
        """The entities the writer derives (`writer_channel`)."""
        return {output.entity for d in self._writer_derived for output in d.outputs}

    def event(self, tick: int, text: str, level: str = "INFO") -> None:
        self.events.append((tick, level, text))

    def advance(self, ticks: int) -> None:
        """`ticks` ticks have been written: a full chunk is sent."""
        if ticks - self.count >= self.chunk_ticks:
            self._send(ticks)

    def _send(self, ticks: int) -> None:
        """The rows of ticks `count .. ticks - 1` and the events logged since the last chunk,
        handed to the writer process (teleop/trace_writer.py), which puts them in the file while
        the loop goes on: the loop's part is the derived channels and one copy of its rings."""
        ticks = min(ticks, self.count + self.chunk_ticks)  # a ring holds one chunk
        rows, start = ticks - self.count, self.count
        for derive in self._derive:
            derive(rows)
        if not self._laid_out:  # the channels are all known once the first chunk is sent
            self.writer.layout(self._buffers, self._every, self._columns, self._scene, self._writer_derived)
            self._laid_out = True
        known = self.channels.keys() | self.derived_entities
        new = sorted(e for e in self.names.keys() - self._named if e in known)
        names = [(entity, tuple(self.names[entity])) for entity in new]
        self._named.update(entity for entity, _ in names)
        counts = [-(-rows // every) for every in self._every]  # a ring's rows of this chunk
        self.writer.chunk(self._buffers, counts, start, rows, self.events[self._events_sent :], names)
        self._events_sent = len(self.events)
        if self.kept is not None:
            for entity, kept in self.kept.items():
                kept[start:ticks] = self.channels[entity][:rows]
        self.count = ticks
        for buffer in self._buffers:
            buffer.fill(np.nan)  # a row a tick does not write stays NaN, as in one long buffer

    def wait_until_ready(self) -> None:
        """Return once the writer can take chunks (the end of a session's set-up): its start-up is
        set-up time, not the loop's."""
        self.writer.wait_until_ready()

    def close(self, ticks: int) -> Path:
        """Write the rows not yet sent (up to `ticks`) and the events; finalize the file."""
        if self.closed:
            return self.path
        self.closed = True
        try:
            self._send(max(ticks, self.count))
        finally:
            try:
                self.writer.close()
            except WriterFailedError as exc:  # the writer's failure, after the run
                raise TraceWriteError(self.path, str(exc)) from exc
            finally:
                self.writer_cpu_s = self.writer.cpu_s
                self.writer_peak_rss_mb = self.writer.peak_rss_mb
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
        chunks = _read(path)
        return chunks, not (prefix.finished or _closed(chunks))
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
        # a cut file (reported as cut), or a long run's, written without one
        warnings.filterwarnings("ignore", "RRD file has no footer")
        return list(RrdReader(path).stream())


def _closed(chunks: list) -> bool:
    """The writer closed the file (its last message: a long run's file has no footer)."""
    return any(chunk.entity_path == f"/{CLOSED_ENTITY}" and chunk.is_static for chunk in chunks)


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
