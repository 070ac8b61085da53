"""Where trials run: an `Executor` maps a function over argument tuples and yields the results as
they complete. Two implementations, no scheduler of our own: `LocalExecutor`, a process pool
on this machine (`concurrent.futures`), and `RayExecutor`, the same function as Ray tasks on a
local Ray instance or a cluster (docs/studies.md, "Executors")."""

from __future__ import annotations

import multiprocessing
import socket
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

# A cluster's address that does not answer within this time (s) is unreachable: refused at once,
# not retried for minutes by Ray's client.
CONNECT_TIMEOUT_S = 5.0


class ExecutorError(RuntimeError):
    """An executor cannot start (Ray missing, a cluster address that does not answer)."""


class Executor:
    """Runs `fn(*args)` for every argument tuple, yielding the results in completion order."""

    def map_unordered(self, fn: Callable[..., Any], items: Iterable[tuple]) -> Iterator[Any]:
        raise NotImplementedError


class LocalExecutor(Executor):
    """A pool of `workers` processes started by "spawn": a forked child would inherit the
    parent's PyBullet client and threads (the trace writer's), which do not survive a fork."""

    def __init__(self, workers: int) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers: got {workers!r}, expected an integer >= 1")
        self.workers = workers

    def map_unordered(self, fn: Callable[..., Any], items: Iterable[tuple]) -> Iterator[Any]:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=self.workers, mp_context=context) as pool:
            pending = {pool.submit(fn, *args) for args in items}
            try:
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for future in done:
                        yield future.result()
            finally:  # the consumer stopped (an exception, Ctrl-C): queued trials are not started
                for future in pending:
                    future.cancel()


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

    def map_unordered(self, fn: Callable[..., Any], items: Iterable[tuple]) -> Iterator[Any]:
        ray = self._start()
        pending: list = []
        try:
            task = ray.remote(num_cpus=1)(fn)
            pending = [task.remote(*args) for args in items]
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    yield ray.get(ref)
        finally:  # the consumer stopped early: the queued tasks are not left to the cluster
            for ref in pending:
                ray.cancel(ref)
            ray.shutdown()


__all__ = ["CONNECT_TIMEOUT_S", "Executor", "ExecutorError", "LocalExecutor", "RayExecutor", "probe"]
