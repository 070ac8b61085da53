"""The trace's writer: a process of its own (`python -m teleop.trace_writer`) that reads the
recorder's chunks from a pipe and writes them to the .rrd with rerun.

Why a process: turning a 0.25 s chunk of the peel's 22 channels into rerun chunks costs about
1.5-2.5 ms of CPU (arrow arrays, `Chunk.from_record_batch`, the flush), 6-10 us a tick. Done in
the loop, that is over the trace's budget; done on a thread of the loop's process, the thread's
many short holds of the interpreter lock slowed the loop by as much (measured: docs/traces.md).
In a process of its own it runs on the other core, and the loop's part is one copy of its rings
into the pipe.

It also makes the file outlive the run: when the run's process ends in any way (SIGKILL
included), the pipe reaches its end, and the writer writes what it was sent and closes the file
with its footer. It ignores SIGINT, SIGTERM and SIGHUP, which the run handles (a Ctrl-C reaches
the whole process group).

The pipe carries messages, each a header (kind, length) and a payload:
- OPEN (first, once, as the run is built): JSON with the file, the session name, the tick (s)
  and whether to end the file with a footer (docs/traces.md, "Memory");
  the writer starts the file (its header, the blueprint, the session's name) while the run's
  world is built;
- LAYOUT (once, before the first chunk): JSON with the rings' widths and rates (a ring of the
  scene's rate holds a row every `every` ticks, and is read by the scene only; the others are
  written as Scalars), each channel's (entity, ring, first column, width) and the scene's
  time-varying entities (`teleop.scene.moving`), and the channels the writer derives from the
  rows it is sent (`teleop.trace_derived`: too costly for the loop), written as Scalars with the
  rest;
- CHUNK: the first tick and the row count, JSON with the events and series names, then each
  ring's rows as float64 bytes (a ring at a rate of `every` ticks: ceil(rows / every) rows);
- ARROW: an arrow IPC stream of rerun-tagged record batches, forwarded as they are (static data
  written once, such as a scene).
"""

from __future__ import annotations

import json
import signal
import struct
import sys
import uuid
from dataclasses import dataclass
from typing import BinaryIO

import numpy as np

HEADER = struct.Struct("<BQ")  # kind, payload length (bytes)
CHUNK_HEAD = struct.Struct("<qqQ")  # first tick, rows, JSON length (bytes)
OPEN, LAYOUT, CHUNK, ARROW = 0, 1, 2, 3
APPLICATION = "vfteleop"
SESSION_ENTITY = "session/name"
CLOSED_ENTITY = "session/closed"  # static, written last: the writer closed the file


@dataclass(frozen=True)
class Column:
    """Where a channel lives: columns `start .. start + width` of ring `ring`."""

    entity: str
    ring: int
    start: int
    width: int


class Writer:
    """The child's side: a rerun recording to the file, fed one message at a time."""

    def __init__(self, opening: dict) -> None:
        import pyarrow as pa
        import rerun as rr

        self.rr, self.pa = rr, pa
        self.dt = float(opening["dt"])
        self.widths: list[int] = []
        self.every: list[int] = []  # each ring's rate: a row every `every` ticks
        self.columns: list[Column] = []
        self.fields: list = []
        self.scene = None  # teleop.scene.moving.Columns, with the scene's entities
        self.moving: list = []
        self.derived: list[tuple] = []  # (calculator, its sources' columns): `_derived`
        recording = rr.RecordingStream(APPLICATION, recording_id=str(uuid.uuid4()), send_properties=False)
        recording.set_log_time_enabled(False)
        # A footer's manifest holds every chunk's metadata in memory until the end (about 330
        # bytes a chunk): the recorder asks for one only when the run is short enough.
        footer = bool(opening.get("footer", True))
        recording.save(opening["path"], write_footer=footer)  # the blueprint comes with the layout
        if opening.get("session") is not None:
            recording.log(SESSION_ENTITY, rr.TextDocument(opening["session"]), static=True)
        recording.flush()
        self.recording = recording
        scalars = next(iter(rr.Scalars.columns(scalars=np.zeros((1, 1))))).component_descriptor()
        index = {"rerun:kind": "index"}
        self.tick_field = pa.field("tick", pa.int64(), metadata={**index, "rerun:index_name": "tick"})
        self.time_field = pa.field(
            "sim_time", pa.duration("ns"), metadata={**index, "rerun:index_name": "sim_time"}
        )
        self.scalars = scalars
        self.offsets: dict[tuple[int, int], object] = {}

    def layout(self, payload: bytes) -> None:
        from teleop.scene.moving import Columns, Moving

        layout = json.loads(payload)
        self.widths = [int(width) for width in layout["ring_widths"]]
        self.every = [int(every) for every in layout.get("ring_every", [1] * len(self.widths))]
        self.columns = [Column(str(e), int(r), int(s), int(w)) for e, r, s, w in layout["columns"]]
        self.tick_columns = [c for c in self.columns if self.every[c.ring] == 1]  # the Scalars
        self.fields = [self._field(column.entity, self.scalars) for column in self.tick_columns]
        self.moving = [Moving.from_json(value) for value in layout.get("scene", [])]
        self.scene = Columns(self.moving, self.recording) if self.moving else None
        self.derived = self._derived(layout.get("derived", []))
        from teleop.blueprint import force_analysis_blueprint  # the session's kind is in its channels

        entities = [column.entity for column in self.columns]
        for calculator, _ in self.derived:
            entities += [output.entity for output in calculator.derivation.outputs]
        self.recording.send_blueprint(force_analysis_blueprint(entities))
        self.recording.flush()

    def _derived(self, values: list[dict]) -> list[tuple]:
        """(calculator, its sources' columns) for each derivation of the layout; its output
        entities' fields join the Scalars'."""
        from teleop.trace_derived import KINDS

        by_entity = {c.entity: c for c in self.tick_columns}
        derived = []
        for value in values:
            calculator = KINDS[value["kind"]].from_json(value).calculator()
            sources = [by_entity[source] for source in calculator.derivation.sources]
            derived.append((calculator, sources))
            for output in calculator.derivation.outputs:
                self.fields.append(self._field(output.entity, self.scalars))
        return derived

    def _field(self, entity: str, scalars):
        metadata = {
            "rerun:kind": "data",
            "rerun:entity_path": f"/{entity}",
            "rerun:archetype": scalars.archetype,
            "rerun:component": scalars.component,
            "rerun:component_type": scalars.component_type,
        }
        column_type = self.pa.list_(self.pa.float64())
        return self.pa.field(f"/{entity}:{scalars.component}", column_type, metadata=metadata)

    def chunk(self, payload: bytes) -> None:
        from rerun.chunk import Chunk

        start, rows, length = CHUNK_HEAD.unpack_from(payload)
        extra = json.loads(payload[CHUNK_HEAD.size : CHUNK_HEAD.size + length])
        rr, recording = self.rr, self.recording
        for entity, names in extra["names"]:
            recording.log(entity, rr.SeriesLines(names=names), static=True)
        if rows > 0:
            rings, offset = [], CHUNK_HEAD.size + length
            for width, every in zip(self.widths, self.every, strict=True):
                count = -(-rows // every)
                rings.append(np.frombuffer(payload, np.float64, count * width, offset).reshape(count, width))
                offset += count * width * 8
            if self.tick_columns:
                blocks = [self.block(rings, column) for column in self.tick_columns]
                for calculator, sources in self.derived:
                    blocks += calculator([self.block(rings, source) for source in sources])
                batch = self.batch(blocks, start, rows, self.fields)
                recording.send_chunks(Chunk.from_record_batch(batch))
            if self.scene is not None:
                self.moving_rows(rings, start, rows)
        for tick, level, text in extra["events"]:
            recording.set_time("tick", sequence=tick)
            recording.set_time("sim_time", duration=tick * self.dt)
            recording.log("events", rr.TextLog(text, level=level))
        recording.flush()  # on disk before the next message is read

    def block(self, rings: list[np.ndarray], column: Column) -> np.ndarray:
        return rings[column.ring][:, column.start : column.start + column.width]

    def batch(self, blocks: list[np.ndarray], start: int, rows: int, fields: list):
        """Every channel's rows (`blocks`, (rows, width) each, in the order of `fields`) in one
        arrow batch, a column each (rerun splits it into a chunk per entity): one call into
        rerun a chunk instead of one a channel (about 50 us each). The times are those
        `rr.TimeColumn` makes."""
        pa = self.pa
        index = np.arange(start, start + rows)
        sim_time = ((index * self.dt) * 1e9).astype("timedelta64[ns]")
        arrays = [pa.array(index), pa.array(sim_time, pa.duration("ns"))]
        count = len(index)
        for block in blocks:
            width = block.shape[1]
            key = (width, count)
            if key not in self.offsets:
                self.offsets[key] = pa.array(np.arange(count + 1, dtype=np.int32) * width)
            arrays.append(pa.ListArray.from_arrays(self.offsets[key], pa.array(block.flatten())))
        schema = pa.schema([self.tick_field, self.time_field, *fields])
        return pa.RecordBatch.from_arrays(arrays, schema=schema)

    def moving_rows(self, rings, start: int, rows: int) -> None:
        """Each scene entity's rows of this chunk, its sources read at its ticks."""
        rr = self.rr
        by_entity = {c.entity: c for c in self.columns}
        for moving in self.moving:
            samples = []
            for source in moving.sources:
                column = by_entity[source]
                step = moving.every // self.every[column.ring]
                samples.append(self.block(rings, column)[::step])
            index = np.arange(start, start + rows, moving.every)
            duration = ((index * self.dt) * 1e9).astype("timedelta64[ns]")
            times = [rr.TimeColumn("tick", sequence=index), rr.TimeColumn("sim_time", duration=duration)]
            entity, columns, per_tick = self.scene.of(moving, samples)
            if per_tick > 1:
                times = [
                    rr.TimeColumn("tick", sequence=np.repeat(index, per_tick)),
                    rr.TimeColumn("sim_time", duration=np.repeat(duration, per_tick)),
                ]
            self.recording.send_columns(entity, indexes=times, columns=columns)

    def arrow(self, payload: bytes) -> None:
        from rerun.chunk import Chunk

        with self.pa.ipc.open_stream(payload) as reader:
            for batch in reader:
                static = not any(b"rerun:index_name" in (f.metadata or {}) for f in batch.schema)
                self.recording.send_chunks(
                    Chunk.from_record_batch(batch, **({"index": None} if static else {}))
                )
        self.recording.flush()

    def close(self) -> None:
        self.recording.log(CLOSED_ENTITY, self.rr.TextDocument("closed"), static=True)
        self.recording.flush()
        self.recording.disconnect()


def _read_exact(stream: BinaryIO, size: int) -> bytes | None:
    """`size` bytes, or None at the end of the pipe (a message cut short is dropped whole)."""
    data = stream.read(size)
    return data if data is not None and len(data) == size else None


def serve(stream: BinaryIO) -> None:
    """Write every message of `stream` until it ends; then close the file with its footer."""
    head = _read_exact(stream, HEADER.size)
    if head is None:
        return
    kind, length = HEADER.unpack(head)
    if kind != OPEN:
        raise ValueError(f"trace writer: first message of kind {kind}, expected the opening ({OPEN})")
    writer = Writer(json.loads(_read_exact(stream, length) or b"{}"))
    # what the layout needs, imported before the run starts
    import teleop.blueprint
    import teleop.scene.moving  # noqa: F401

    print("ready", flush=True)  # the recorder waits for this line before the loop starts
    try:
        while (head := _read_exact(stream, HEADER.size)) is not None:
            kind, length = HEADER.unpack(head)
            payload = _read_exact(stream, length)
            if payload is None:
                break
            if kind == CHUNK:
                writer.chunk(payload)
            elif kind == LAYOUT:
                writer.layout(payload)
            elif kind == ARROW:
                writer.arrow(payload)
            else:
                raise ValueError(f"trace writer: message of unknown kind {kind}")
    finally:
        writer.close()


def main() -> int:
    for name in ("SIGINT", "SIGTERM", "SIGHUP"):  # the run handles them; the pipe's end stops us
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_IGN)
    try:
        serve(sys.stdin.buffer)
    except Exception as exc:  # reported to the recorder, which raises TraceWriteError
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    finally:
        print(json.dumps({"peak_rss_kb": _peak_rss_kb()}), flush=True)
    return 0


def _peak_rss_kb() -> int | None:
    """This program's own peak resident memory (VmHWM, KiB): ru_maxrss would also count the
    run's process it was forked from, before the exec."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


if __name__ == "__main__":
    sys.exit(main())
