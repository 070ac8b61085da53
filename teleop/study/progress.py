"""A progress bar over a study's trials on stderr: done/total, failed, elapsed, ETA. On a terminal
one line is rewritten in place; elsewhere (a log, CI) each update is a line of its own."""

from __future__ import annotations

import sys
import time
from typing import TextIO

_WIDTH = 30  # characters of the bar


def clock(seconds: float) -> str:
    """Seconds as h:mm:ss (m:ss under an hour); `--:--` when unknown."""
    if seconds != seconds or seconds == float("inf"):
        return "--:--"
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class Progress:
    """Counts the trials of a run: `total` to do, of which `skipped` were already done (resumed:
    shown done, but not counted in the rate the ETA is drawn from)."""

    def __init__(
        self, total: int, skipped: int = 0, *, stream: TextIO | None = None, enabled: bool = True
    ) -> None:
        self.total, self.skipped, self.done, self.failed = total, skipped, skipped, 0
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.perf_counter()

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        ran = self.done - self.skipped
        eta = elapsed / ran * (self.total - self.done) if ran else float("nan")
        filled = _WIDTH * self.done // max(self.total, 1)
        failed = f", {self.failed} failed" if self.failed else ""
        return (
            f"[{'#' * filled}{'.' * (_WIDTH - filled)}] trials {self.done}/{self.total}{failed}"
            f"  elapsed {clock(elapsed)}  ETA {clock(eta) if self.done < self.total else '0:00'}"
        )

    def show(self) -> None:
        if not self.enabled:
            return
        if self.tty:
            print(f"\r{self.line()}", end="", file=self.stream, flush=True)
        else:
            print(self.line(), file=self.stream, flush=True)

    def advance(self, *, failed: bool = False) -> None:
        """One more trial done (`failed`: its row is an error)."""
        self.done += 1
        self.failed += failed
        self.show()

    def close(self) -> None:
        if self.enabled and self.tty:
            print(file=self.stream, flush=True)


__all__ = ["Progress", "clock"]
