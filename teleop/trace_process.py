"""The recorder's handle on its writer process (teleop/trace_writer.py): it starts it, sends it
the rings' layout and then each chunk, and waits for it at the end. In a study's trial the
writer runs in the trial's own process instead (`writer_in_process`, `InProcessWriter`): the
same messages, written by the same `Writer` within the recorder's call, so that a trial costs
its worker's core only and starts no process (docs/studies.md, "Throughput").

The loop's part of a chunk is one write of its rings' bytes to the pipe; the pipe is the only
buffer between the two, so memory stays at a chunk or two whatever the duration, and a writer
that falls behind slows the loop rather than dropping a chunk. A writer that fails (a full
disk, a crash) makes the writes fail: the failure is kept, nothing more is sent, and `close`
raises it after the run (never inside the loop)."""

from __future__ import annotations

import contextlib
import contextvars
import json
import os
import select
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from teleop.trace_writer import ARROW, CHUNK, CHUNK_HEAD, HEADER, LAYOUT, OPEN, Column, Writer

STARTUP_S = 60.0  # s: the longest the writer may take to start (imports, the file opened)
PIPE_BYTES = 1 << 20  # a chunk of every shipped session fits: the write does not wait


class WriterFailedError(OSError):
    """The writer process failed; its message is the writer's."""


class Messages:
    """The messages to a writer (teleop/trace_writer.py), each one `_send(kind, parts)`: a
    writer process's pipe and an in-process `Writer` take the same bytes."""

    def layout(
        self,
        rings: Sequence[np.ndarray],
        every: Sequence[int],
        columns: Sequence[Column],
        scene: Sequence = (),
        derived: Sequence = (),
    ) -> None:
        """The rings' widths and rates, where each channel lives in them, the scene's
        time-varying entities (`teleop.scene.moving.Moving`) and the channels the writer derives
        (`teleop.trace_derived`): once, before the first chunk."""
        layout = {
            "ring_widths": [ring.shape[1] for ring in rings],
            "ring_every": list(every),
            "columns": [[c.entity, c.ring, c.start, c.width] for c in columns],
            "scene": [moving.to_json() for moving in scene],
            "derived": [derivation.to_json() for derivation in derived],
        }
        self._send(LAYOUT, [json.dumps(layout).encode()])

    def chunk(
        self, rings: Sequence[np.ndarray], counts: Sequence[int], start: int, rows: int, events, names
    ) -> None:
        """The first `counts[i]` rows of each ring i (ticks `start .. start + rows - 1`), the
        events and series names."""
        extra = json.dumps({"events": list(events), "names": [[e, list(n)] for e, n in names]}).encode()
        parts = [CHUNK_HEAD.pack(start, rows, len(extra)), extra]
        parts += [
            np.ascontiguousarray(ring[:count]).reshape(-1).view(np.uint8)
            for ring, count in zip(rings, counts, strict=True)
        ]
        self._send(CHUNK, parts)

    def arrow(self, payload: bytes) -> None:
        """An arrow IPC stream of rerun-tagged record batches, written as they are."""
        self._send(ARROW, [payload])


class WriterProcess(Messages):
    """A running writer; after `close`, `cpu_s`: the CPU time it used (s), the trace's cost off
    the loop, and `peak_rss_mb`: its peak resident memory (MB of 2^20 bytes)."""

    def __init__(self, path: Path, session: str | None, dt: float, footer: bool = True) -> None:
        # the writer imports this tree's code, whatever the interpreter's path says
        root = str(Path(__file__).resolve().parents[1])
        search = os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")]))
        environment = {**os.environ, "PYTHONPATH": search}
        self.errors = tempfile.TemporaryFile()  # noqa: SIM115 (closed in close())
        self.process = subprocess.Popen(
            [sys.executable, "-m", "teleop.trace_writer"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,  # "ready", then its figures at the end
            stderr=self.errors,
            env=environment,
        )
        self.pipe = self.process.stdin.fileno()
        _widen(self.pipe)
        self.failure: str | None = None
        self.cpu_s = 0.0
        self.ready = False
        self.peak_rss_mb = 0.0
        self._send(OPEN, [_opening(path, session, dt, footer)])

    def wait_until_ready(self, timeout_s: float = STARTUP_S) -> None:
        """Wait (at set-up) until the writer has started the file and can take chunks as fast as
        they come: started later, its 0.6 s or so of imports would let ten chunks of the peel
        fill the pipe, and the loop would wait on it. A writer that does not start in time is
        a failure (raised at close)."""
        if self.failure is not None or self.ready:
            return
        readable, _, _ = select.select([self.process.stdout], [], [], timeout_s)
        line = self.process.stdout.readline() if readable else b""
        if line.strip() == b"ready":
            self.ready = True
            return
        self.failure = f"the writer process did not start within {timeout_s:g} s"
        self.process.kill()

    def _send(self, kind: int, parts: list) -> None:
        if self.failure is not None:
            return
        length = sum(memoryview(part).nbytes for part in parts)
        try:
            for part in [HEADER.pack(kind, length), *parts]:
                view = memoryview(part)
                while view:
                    view = view[os.write(self.pipe, view) :]
        except OSError as exc:  # the writer is gone: say why at close
            self.failure = f"the writer process stopped ({exc.strerror or exc})"

    def close(self) -> None:
        """End the pipe, wait for the writer to close the file; raise WriterFailedError."""
        with contextlib.suppress(OSError):  # a writer already gone: its status says why
            self.process.stdin.close()
        if self.process.returncode is None:  # not reaped yet (by a test's wait): its CPU time too
            _, status, usage = os.wait4(self.process.pid, 0)
            self.process.returncode = os.waitstatus_to_exitcode(status)
            self.cpu_s = usage.ru_utime + usage.ru_stime
        with contextlib.suppress(ValueError, IndexError, TypeError):
            self.peak_rss_mb = json.loads(self.process.stdout.read().splitlines()[-1])["peak_rss_kb"] / 1024.0
        self.process.stdout.close()
        self.errors.seek(0)
        message = self.errors.read().decode(errors="replace").strip()
        self.errors.close()
        if self.process.returncode != 0 or self.failure is not None:
            detail = message.splitlines()[-1] if message else f"exit code {self.process.returncode}"
            raise WriterFailedError(f"{self.failure or 'the writer process failed'}: {detail}")


class InProcessWriter(Messages):
    """The writer in this process: each message is written by a `Writer` within the call that
    sends it (the chunk is on disk when `chunk` returns), so a trace costs this process's core
    and no process start-up. A writer's failure is kept, nothing more is written, and `close`
    raises it (never the loop's calls). `cpu_s`: the CPU time (s) of those calls, on the loop's
    thread; `peak_rss_mb` is 0.0: the writer's memory is this process's."""

    def __init__(self, path: Path, session: str | None, dt: float, footer: bool = True) -> None:
        self.failure: str | None = None
        self.cpu_s = 0.0
        self.peak_rss_mb = 0.0
        self.writer: Writer | None = None
        self._send(OPEN, [_opening(path, session, dt, footer)])

    def wait_until_ready(self, timeout_s: float = STARTUP_S) -> None:
        """Nothing to wait for: the file was started by the constructor."""

    def _send(self, kind: int, parts: list) -> None:
        if self.failure is not None:
            return
        start = time.thread_time()
        try:
            payload = b"".join(parts)
            if kind == OPEN:
                self.writer = Writer(json.loads(payload))
            elif kind == CHUNK:
                self.writer.chunk(payload)
            elif kind == LAYOUT:
                self.writer.layout(payload)
            else:
                self.writer.arrow(payload)
        except Exception as exc:  # the writer's failure (a full disk): raised at close, after the run
            self.failure = f"the trace writer failed ({type(exc).__name__}: {exc})"
        self.cpu_s += time.thread_time() - start

    def close(self) -> None:
        """Close the file (its footer, `session/closed`); raise WriterFailedError."""
        start = time.thread_time()
        try:
            if self.writer is not None:
                self.writer.close()
        except Exception as exc:
            self.failure = self.failure or f"the trace writer failed ({type(exc).__name__}: {exc})"
        self.cpu_s += time.thread_time() - start
        if self.failure is not None:
            raise WriterFailedError(self.failure)


# True within `writer_in_process`: `start_writer` gives an InProcessWriter.
_IN_PROCESS: contextvars.ContextVar[bool] = contextvars.ContextVar("trace_writer_in_process", default=False)


@contextlib.contextmanager
def writer_in_process() -> Iterator[None]:
    """Within it, the traces started (`start_writer`) are written in this process: a study's
    trial, whose worker's core is its budget (a writer process of its own would compete with
    the other workers for the cores and pay its start-up every trial)."""
    token = _IN_PROCESS.set(True)
    try:
        yield
    finally:
        _IN_PROCESS.reset(token)


def start_writer(path: Path, session: str | None, dt: float, footer: bool = True) -> Messages:
    """The writer of a trace at `path`: a process of its own (WriterProcess), or within
    `writer_in_process` this process's (InProcessWriter)."""
    kind = InProcessWriter if _IN_PROCESS.get() else WriterProcess
    return kind(path, session, dt, footer=footer)


def _opening(path: Path, session: str | None, dt: float, footer: bool) -> bytes:
    """The OPEN message's payload."""
    return json.dumps({"path": str(path), "session": session, "dt": dt, "footer": footer}).encode()


def _widen(pipe: int) -> None:
    """A pipe of PIPE_BYTES where Linux allows it (F_SETPIPE_SZ); elsewhere the default."""
    try:
        import fcntl

        fcntl.fcntl(pipe, getattr(fcntl, "F_SETPIPE_SZ", 1031), PIPE_BYTES)
    except OSError:
        pass
