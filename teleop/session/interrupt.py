"""Stopping a run on SIGTERM, SIGHUP or SIGINT: the runner checks a flag once a tick, ends the
run at the end of that tick, records "interrupted by SIGxxx" and writes the chunk in hand; the
command line then exits with 128 + the signal's number. The handler only sets the flag: nothing
of a tick is left half done. A second signal ends the process at once (with 128 + its number):
every chunk written before is already in the file, flushed when it was sent."""

from __future__ import annotations

import os
import signal
from types import FrameType

SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP", "SIGINT") if hasattr(signal, name))


class SessionInterruptedError(Exception):
    """The run was stopped by a signal; its trace holds the ticks run and the event."""

    def __init__(self, signum: int, ticks: int) -> None:
        self.signum, self.ticks = signum, ticks
        super().__init__(f"interrupted by {signal.Signals(signum).name} after {ticks} ticks")


class Interrupt:
    """While entered (main thread only), the first of SIGNALS received: `signum` (0: none)."""

    def __init__(self) -> None:
        self.signum = 0
        self._previous: dict[int, object] = {}

    def __enter__(self) -> Interrupt:
        for signum in SIGNALS:
            self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc_info) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signum:  # a second signal while the run stops: stop now
            os._exit(128 + signum)
        self.signum = signum


class NoInterrupt:
    """A run nothing can interrupt (`signum` stays 0): run_session called without one."""

    signum = 0
