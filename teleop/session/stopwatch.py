"""Wall time per stage of a tick, kept out of the control law's lines."""

from __future__ import annotations

import time

STAGES = ("operator", "master_loop", "controller", "physics", "trace")
OPERATOR, MASTER_LOOP, CONTROLLER, PHYSICS, TRACE = range(len(STAGES))


class Stopwatch:
    """`lap(stage)` charges the wall time since the last lap (or `skip()`) to `stage`; `skip()`
    restarts the lap without charging it (work no stage owns). A pipeline's `tick` calls one
    of them at each boundary between its stages."""

    def __init__(self) -> None:
        self.totals = [0.0] * len(STAGES)
        self._clock = time.perf_counter
        self._last = self._clock()

    def skip(self) -> None:
        self._last = self._clock()

    def lap(self, stage: int) -> None:
        now = self._clock()
        self.totals[stage] += now - self._last
        self._last = now

    def per_tick_us(self, ticks: int) -> dict[str, float]:
        """Each stage's mean wall time per tick, in us."""
        return {
            stage: round(total / max(ticks, 1) * 1e6, 1)
            for stage, total in zip(STAGES, self.totals, strict=True)
        }
