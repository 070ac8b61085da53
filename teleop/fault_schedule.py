"""Faults injected into a session on a schedule (the `faults:` section), to test that each one
is detected, reported and reacted to (docs/safety.md):

```yaml
faults:
  - {kind: tip_sensor_dead, start: 2.0, end: 2.5}     # s; every tip reading is missing
  - {kind: handle_sensor_dead, start: 1.0, end: 1.2}  # every handle reading is missing
  - {kind: slave_stall, start: 3.0, end: 3.1}         # the slave's controller and samples stop
  - {kind: non_finite_feedback, start: 4.0, end: 4.01} # the feedback force sent to the master is NaN
  - {kind: non_finite_intent, start: 5.0, end: 5.01}   # the intent sent to the slave is NaN
```
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from core.config import Reader

KINDS = ("tip_sensor_dead", "handle_sensor_dead", "slave_stall", "non_finite_feedback", "non_finite_intent")


@dataclass(frozen=True)
class FaultWindow:
    kind: str
    start: float  # s
    end: float  # s


# The kinds each mode has: a fault with nothing to act on would be silent.
MODE_KINDS = {
    "cooperative": ("tip_sensor_dead", "handle_sensor_dead", "slave_stall", "non_finite_intent"),
    "teleop": ("tip_sensor_dead", "slave_stall", "non_finite_feedback", "non_finite_intent"),
}


def parse_faults(
    reader: Reader, data: object, mode: str = "teleop", duration: float = math.inf
) -> tuple[FaultWindow, ...]:
    """The schedule from its YAML list; a ConfigError on a bad entry, a kind the session's
    `mode` has no use for, or a window starting after its `duration` (s)."""
    if data is None:
        return ()
    windows = []
    for index, entry in enumerate(reader.sequence(data, "faults", "{kind, start, end}")):
        where = f"faults[{index}]"
        table = reader.mapping(entry, where, ("kind", "start", "end"))
        kind = reader.enum(table["kind"], f"{where}.kind", KINDS)
        if kind not in MODE_KINDS[mode]:
            raise reader.fail(f"{where}.kind", kind, f"in {mode} mode one of {', '.join(MODE_KINDS[mode])}")
        start = reader.seconds(table["start"], f"{where}.start")
        end = reader.seconds(table["end"], f"{where}.end")
        if end <= start:
            raise reader.fail(f"{where}.end", table["end"], f"after start ({table['start']} s)")
        if start >= duration:
            raise reader.fail(f"{where}.start", table["start"], f"before the session's end ({duration:g} s)")
        windows.append(FaultWindow(kind, start, end))
    return tuple(windows)


class FaultSchedule:
    """Which injected faults are on at a tick: attributes named after the kinds, updated by
    `at(tick)` (a few comparisons; nothing at all for an empty schedule)."""

    def __init__(self, windows: tuple[FaultWindow, ...], tick_s: float) -> None:
        ticks = [(w.kind, round(w.start / tick_s), round(w.end / tick_s)) for w in windows]
        self._by_kind = tuple(tuple((a, b) for k, a, b in ticks if k == kind) for kind in KINDS)
        self._any = bool(ticks)
        self.tip_sensor_dead = self.handle_sensor_dead = self.slave_stall = False
        self.non_finite_feedback = self.non_finite_intent = False

    def at(self, tick: int) -> None:
        if not self._any:
            return
        on = [any(start <= tick < end for start, end in spans) for spans in self._by_kind]
        # In the order of KINDS.
        self.tip_sensor_dead, self.handle_sensor_dead, self.slave_stall = on[0], on[1], on[2]
        self.non_finite_feedback, self.non_finite_intent = on[3], on[4]
