"""Where trials run: an `Executor` maps a function over argument tuples and yields the results as
they complete. Two implementations, no scheduler of our own: `LocalExecutor`, a process pool
on this machine (`concurrent.futures`), and `RayExecutor`, the same function as Ray tasks on a
local Ray instance or a cluster (docs/studies.md, "Executors")."""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import multiprocessing
import os
import signal
import socket
import sys
import time
from collections import deque
from collections.abc import Callable, Generator, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

# A cluster's address that does not answer within this time (s) is unreachable: refused at once,
# not retried for minutes by Ray's client.
CONNECT_TIMEOUT_S = 5.0


class ExecutorError(RuntimeError):
    """An executor cannot start (Ray missing, a cluster address that does not answer)."""


# `died(args, reason)`: the result to give for an item whose worker process died running it
# (twice: alone the second time), e.g. an error row; None: the executor's failure is raised.
Died = Callable[[tuple, str], Any] | None


class Executor:
    """Runs `fn(*args)` for every argument tuple, yielding the results in completion order. An
    item whose worker process dies (a segfault, an OOM kill) gives `died(args, reason)` when
    `died` is given, so that one such trial does not stop the others."""

    def map_unordered(
        self, fn: Callable[..., Any], items: Iterable[tuple], died: Died = None
    ) -> Iterator[Any]:
        raise NotImplementedError


class LocalExecutor(Executor):
    """A pool of `workers` processes started by "spawn": a forked child would inherit the
    parent's PyBullet client and threads (the trace writer's), which do not survive a fork.

    At most one item per worker is in flight (the next is submitted as one finishes), so that
    when a worker dies (BrokenProcessPool: the whole pool is lost) the items that may have
    killed it are known: each is run again alone in a fresh single-worker pool, where one that
    kills its worker again is the culprit (`died`); the rest go on in a fresh pool."""

    def __init__(self, workers: int) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers: got {workers!r}, expected an integer >= 1")
        self.workers = workers

    def map_unordered(
        self, fn: Callable[..., Any], items: Iterable[tuple], died: Died = None
    ) -> Iterator[Any]:
        queue = deque(items)
        while queue:
            suspects = yield from self._pooled(fn, queue)
            for args in suspects:
                yield _alone(fn, args, died)

    def _pooled(self, fn: Callable[..., Any], queue: deque) -> Generator[Any, None, list[tuple]]:
        """Run `queue`'s items (taken from it) on one pool, yielding the results; the items in
        flight when the pool broke (their worker died), or [] when the queue is done."""
        with _pool(self.workers) as pool:
            running: dict[Future, tuple] = {}
            try:
                while queue or running:
                    self._fill(pool, fn, queue, running)
                    wait(running, return_when=FIRST_COMPLETED)
                    if _broken(running):
                        wait(running)  # a broken pool fails every future it holds at once
                    finished = [f for f in running if f.done() and not _died(f)]
                    for future in finished:
                        del running[future]
                    # the next items start before the results are handed on: a worker does not
                    # wait while the consumer writes a row (its fsync), and the pool is not
                    # idle while the consumer runs
                    self._fill(pool, fn, queue, running)
                    for future in finished:
                        yield future.result()
                    if running and all(f.done() for f in running):
                        return list(running.values())
            finally:  # the consumer stopped (an exception, Ctrl-C): queued items are not started
                for future in running:
                    future.cancel()
        return []

    def _fill(
        self, pool: ProcessPoolExecutor, fn: Callable[..., Any], queue: deque, running: dict[Future, tuple]
    ) -> None:
        """Submit `queue`'s next items (taken from it) until each worker has one in flight; none
        once the pool is broken."""
        while queue and len(running) < self.workers and not _broken(running):
            try:
                running[pool.submit(fn, *queue[0])] = queue[0]
            except BrokenProcessPool:  # broken before its futures say so
                if not running:  # no trial of ours broke it: the executor's failure
                    raise
                return
            queue.popleft()


def _pool(workers: int) -> ProcessPoolExecutor:
    context = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=start_worker, initargs=(os.getpid(),)
    )


def start_worker(parent: int) -> None:
    """A pool worker's initializer: it dies with its parent (`die_with_parent`), and it ends
    without the interpreter's teardown (`_end_at_once`)."""
    die_with_parent(parent)
    atexit.register(_end_at_once)


def _end_at_once() -> None:
    """A worker's exit handler: flush its output and end the process, skipping the handlers
    registered before it (multiprocessing's, rerun's: a worker has no child process, and every
    trial's trace was closed by its trial) and the interpreter's teardown. A worker ends only
    when the pool shuts down, every result sent; that teardown (freeing every object of the
    session stack) cost about 0.4 CPU-s a worker, waited for in the pool's shutdown (4.3 s of
    wall time on the loaded machine, against 0.1 s now)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):  # a stream already closed: nothing to flush
            stream.flush()
    os._exit(0)


_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def die_with_parent(parent: int) -> None:
    """A pool worker's initializer: on Linux the worker is sent SIGKILL when its parent dies
    (prctl PR_SET_PDEATHSIG), so that a study killed with SIGKILL leaves no orphan worker
    running its trial; elsewhere nothing is set. A worker whose parent `parent` (a pid) is
    already gone (it died before the prctl took effect) exits at once."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
            error = ctypes.get_errno()
            raise OSError(error, f"prctl(PR_SET_PDEATHSIG): {os.strerror(error)}")
    if os.getppid() != parent:
        os._exit(1)


def _died(future: Future) -> bool:
    return not future.cancelled() and isinstance(future.exception(), BrokenProcessPool)


def _broken(running: dict[Future, tuple]) -> bool:
    return any(f.done() and _died(f) for f in running)


def _alone(fn: Callable[..., Any], args: tuple, died: Died) -> Any:
    """`fn(*args)` in a fresh pool of one worker; if that worker dies too, `died(args, how)`
    (None: BrokenProcessPool is raised)."""
    with _pool(1) as pool:
        future = pool.submit(fn, *args)
        # the worker's Process, for its exit code (the pool keeps it privately; absent: unknown)
        processes = list(getattr(pool, "_processes", {}).values())
        try:
            return future.result()
        except BrokenProcessPool:
            if died is None:
                raise
            return died(args, _how(processes))


def _how(processes: list) -> str:
    """How the worker ended: `signal SIGKILL`, `exit code 3`, or `exit code unknown`."""
    for process in processes:
        code = _exit_code(process)
        if code is not None and code < 0:
            try:
                return f"signal {signal.Signals(-code).name}"
            except ValueError:
                return f"signal {-code}"
        if code is not None:
            return f"exit code {code}"
    return "exit code unknown"


def _exit_code(process, timeout: float = 5.0) -> int | None:
    """The process's exit code once it has ended (None: not within `timeout` s). The pool's own
    thread may reap the worker first: between its waitpid and its setting the code, ours finds
    no child and reads None, so the code is read again until that thread has set it."""
    deadline = time.monotonic() + timeout
    process.join(timeout=timeout)
    while process.exitcode is None and time.monotonic() < deadline:
        time.sleep(0.01)
    return process.exitcode


def probe(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Raise ExecutorError unless `host:port` (or `ray://host:port`) accepts a TCP connection
    within `timeout` s; "auto" (Ray finds the local cluster) is left to Ray."""
    if address == "auto":
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ExecutorError(f"--ray-address {address!r}: expected host:port, ray://host:port or auto")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise ExecutorError(
            f"--ray-address {address}: no Ray cluster answers there within {timeout:g} s ({exc})"
        ) from None


class RayExecutor(Executor):
    """The function as Ray tasks (one CPU each): on the cluster at `address`, or on a local Ray
    instance of `num_cpus` CPUs (None: all). Ray is started by the first `map_unordered` and shut
    down when it ends. Raises ExecutorError when Ray is missing or `address` does not answer."""

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        if num_cpus is not None and (
            isinstance(num_cpus, bool) or not isinstance(num_cpus, int) or num_cpus < 1
        ):
            raise ValueError(f"num_cpus: got {num_cpus!r}, expected an integer >= 1")
        self.address, self.num_cpus = address, num_cpus
        # Checked here, before the study claims its folder: Ray missing, a cluster not answering.
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ExecutorError(
                "--executor ray: Ray is not installed (pip install 'vfteleop[cluster]')"
            ) from None
        if address is not None:
            probe(address)

    def _start(self) -> Any:
        import ray

        try:
            if self.address is not None:
                ray.init(address=self.address, log_to_driver=False)
            else:
                ray.init(num_cpus=self.num_cpus, include_dashboard=False, log_to_driver=False)
        except Exception as exc:  # Ray's own: a cluster that refuses us (version, authentication)
            where = self.address or "a local instance"
            raise ExecutorError(
                f"--executor ray: cannot start Ray on {where} ({type(exc).__name__}: {exc})"
            ) from None
        return ray

    def map_unordered(
        self, fn: Callable[..., Any], items: Iterable[tuple], died: Died = None
    ) -> Iterator[Any]:
        ray = self._start()
        pending: dict = {}
        try:
            # a task whose worker dies is retried once by Ray, as the local pool reruns it alone
            task = ray.remote(num_cpus=1, max_retries=1)(fn)
            pending = {task.remote(*args): args for args in items}
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    args = pending.pop(ref)
                    try:
                        result = ray.get(ref)
                    except ray.exceptions.WorkerCrashedError as exc:  # Ray says the worker died
                        if died is None:
                            raise
                        result = died(args, f"Ray: {type(exc).__name__}")
                    yield result
        finally:  # the consumer stopped early: the queued tasks are not left to the cluster
            for ref in pending:
                ray.cancel(ref)
            ray.shutdown()


__all__ = ["CONNECT_TIMEOUT_S", "Died", "Executor", "ExecutorError", "LocalExecutor", "RayExecutor", "probe"]
