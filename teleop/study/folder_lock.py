"""One study run per results folder: a run holds an exclusive lock on DIR/.study.lock for as
long as it runs (docs/studies.md: `--out`), and a second run into the same folder is refused at
once, naming the holder. Without it, two runs started into one folder each find every trial
missing, run all of them (twice the work, on the same cores) and write the same kept traces at
once, so that a trace's reader finds another writer's bytes in it (rerun's "CRC check failed":
docs/study_sinus_boundary.md, where it happened). The lock is the kernel's (flock): it goes
with the process, so a killed run leaves no stale lock."""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from teleop.study.results import ResultsFolderError

LOCK_NAME = ".study.lock"


class FolderBusyError(ResultsFolderError):
    """Another study run holds the results folder."""


@contextlib.contextmanager
def exclusive(out: Path) -> Iterator[None]:
    """Hold `out`'s lock for the block; FolderBusyError if another run holds it, ResultsFolderError
    if the folder's lock file cannot be opened. An `out` that is not a folder, or cannot be made,
    is left to `Results.claim` to refuse (its messages). flock excludes runs on one host (and
    across NFSv4 clients; not over NFSv3 without its lock manager)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError:
        yield
        return
    try:
        handle = open(out / LOCK_NAME, "a+")  # noqa: SIM115 (held for the block, closed below)
    except OSError as error:  # a folder without its lock would run unguarded: refused, not skipped
        raise ResultsFolderError(f"--out {out}: cannot open its lock {out / LOCK_NAME}: {error}") from None
    with handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise FolderBusyError(
                f"--out {out}: another teleop study is running into it ({holder}); wait for it to"
                " end or choose another --out (two runs would each run every trial and write the"
                " same kept traces at once)"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"pid {os.getpid()}\n")
        handle.flush()
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


__all__ = ["LOCK_NAME", "FolderBusyError", "exclusive"]
