"""Faults injected into a session on a schedule (the `faults:` section), to test that each one
is detected, reported and reacted to (docs/safety.md):

```yaml
faults:
  - {kind: tip_sensor_dead, start: 2.0, end: 2.5}     # s; every tip reading is missing
  - {kind: handle_sensor_dead, start: 1.0, end: 1.2}  # every handle reading is missing
  - {kind: slave_stall, start: 3.0, end: 3.1}         # the slave's controller and samples stop
  - {kind: non_finite_feedback, start: 4.0, end: 4.01} # the feedback force sent to the master is NaN
  - {kind: non_finite_intent, start: 5.0, end: 5.01}   # the intent sent to the slave is NaN
  - {kind: tip_sensor_bias, start: 6.0, end: 6.5, bias: [0, 0, 0.002]}  # N added to each tip reading
```

`bias` (N, 3 numbers, world axes) belongs to `tip_sensor_bias` only: a step in the tip sensor's
offset the loop cannot tell from force. It is reported as an episode of its own (the injection is
known to the simulator), since nothing downstream can detect it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from core import schema as js
from core.config import Reader

KINDS = (
    "tip_sensor_dead",
    "handle_sensor_dead",
    "slave_stall",
    "non_finite_feedback",
    "non_finite_intent",
    "tip_sensor_bias",
)
_NO_BIAS = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class FaultWindow:
    kind: str
    start: float  # s
    end: float  # s
    bias: tuple[float, float, float] = _NO_BIAS  # N: tip_sensor_bias only


# The kinds each mode has: a fault with nothing to act on would be silent.
MODE_KINDS = {
    "cooperative": (
        "tip_sensor_dead",
        "handle_sensor_dead",
        "slave_stall",
        "non_finite_intent",
        "tip_sensor_bias",
    ),
    "teleop": (
        "tip_sensor_dead",
        "slave_stall",
        "non_finite_feedback",
        "non_finite_intent",
        "tip_sensor_bias",
    ),
    # No robot, no controller, nothing reads the handle: only the tip sensor's faults apply.
    "freehand": ("tip_sensor_dead", "tip_sensor_bias"),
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
        table = reader.mapping(entry, where, ("kind", "start", "end"), ("bias",))
        kind = reader.enum(table["kind"], f"{where}.kind", KINDS)
        bias = _bias(reader, table, kind, where)
        if kind not in MODE_KINDS[mode]:
            raise reader.fail(f"{where}.kind", kind, f"in {mode} mode one of {', '.join(MODE_KINDS[mode])}")
        start = reader.seconds(table["start"], f"{where}.start")
        end = reader.seconds(table["end"], f"{where}.end")
        if end <= start:
            raise reader.fail(f"{where}.end", table["end"], f"after start ({table['start']} s)")
        if start >= duration:
            raise reader.fail(f"{where}.start", table["start"], f"before the session's end ({duration:g} s)")
        windows.append(FaultWindow(kind, start, end, bias))
    return tuple(windows)


def _bias(reader: Reader, table: dict, kind: str, where: str) -> tuple[float, float, float]:
    """The `bias` (N) of a tip_sensor_bias window, required there and refused elsewhere."""
    if kind != "tip_sensor_bias":
        if "bias" in table:
            raise reader.fail(f"{where}.bias", table["bias"], "no bias (only tip_sensor_bias has one)")
        return _NO_BIAS
    if "bias" not in table:
        raise reader.fail(f"{where}.bias", None, "a bias for tip_sensor_bias: [x, y, z] (N)")
    x, y, z = reader.vector(table["bias"], f"{where}.bias", unit="N").tolist()
    return x, y, z


def schema() -> js.Schema:
    """The JSON Schema of the `faults:` section (null: none). The kinds a mode allows and a
    start before the session's end are checked with the session (`teleop.session.config`)."""
    window = js.mapping(
        {
            "kind": js.enum(KINDS),
            "start": js.seconds(),
            "end": js.seconds(note="After the start."),
            "bias": js.vector(unit="N", note="Added to each tip reading (world axes): tip_sensor_bias only."),
        },
        ("kind", "start", "end"),
    )
    biased = {"properties": {"kind": {"const": "tip_sensor_bias"}}, "required": ["kind"]}
    window.update({"if": biased, "then": {"required": ["bias"]}, "else": {"not": {"required": ["bias"]}}})
    return {"type": ["array", "null"], "items": window}


class FaultSchedule:
    """Which injected faults are on at a tick: attributes named after the kinds, updated by
    `at(tick)` (a few comparisons; nothing at all for an empty schedule). `tip_sensor_bias` is
    the tip readings' offset (N, the sum of the open bias windows), `tip_sensor_biased` whether
    one is open."""

    def __init__(self, windows: tuple[FaultWindow, ...], tick_s: float) -> None:
        ticks = [(w.kind, round(w.start / tick_s), round(w.end / tick_s)) for w in windows]
        self._by_kind = tuple(tuple((a, b) for k, a, b in ticks if k == kind) for kind in KINDS)
        self._any = bool(ticks)
        self._biases = tuple(
            (round(w.start / tick_s), round(w.end / tick_s), w.bias)
            for w in windows
            if w.kind == "tip_sensor_bias"
        )
        self.tip_sensor_dead = self.handle_sensor_dead = self.slave_stall = False
        self.non_finite_feedback = self.non_finite_intent = self.tip_sensor_biased = False
        self.tip_sensor_bias = _NO_BIAS

    def at(self, tick: int) -> None:
        if not self._any:
            return
        on = [any(start <= tick < end for start, end in spans) for spans in self._by_kind]
        # In the order of KINDS.
        self.tip_sensor_dead, self.handle_sensor_dead, self.slave_stall = on[0], on[1], on[2]
        self.non_finite_feedback, self.non_finite_intent = on[3], on[4]
        if on[5] or self.tip_sensor_biased:  # the offset changes only at a window's edge
            self.tip_sensor_biased = on[5]
            self.tip_sensor_bias = _offset(self._biases, tick)


def _offset(biases: tuple, tick: int) -> tuple[float, float, float]:
    """The sum (N) of the biases whose window [start, end) holds `tick`."""
    x = y = z = 0.0
    for start, end, (bx, by, bz) in biases:
        if start <= tick < end:
            x, y, z = x + bx, y + by, z + bz
    return x, y, z
