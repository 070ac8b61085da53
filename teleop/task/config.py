"""The session's `task` section (cooperative mode): a task sequence of virtual fixtures on the
needle (docs/study_suturing.md).

    task:
      kind: suture               # the one kind: teleop/task/suture.py
      button_segment: 6          # the script segment at which the operator presses the button
      band: 1.0e-4               # m: the fixtures' tolerance (at least the reach)
      reach: 5.0e-5              # m: a frame this near its point has reached it
      align_deg: 0.5             # the needle plane's alignment tolerance
      puncture_force: 0.002      # N: the tip-force estimate (filtered) that ends the puncture

It needs the sim's `needle_pad` tissue (the marked points and the needle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from core import schema as js
from core.config import Reader
from sims.needle_pad_spec import NeedlePadSpec
from sims.registration import RegisteredPhantom
from teleop.controller.constraints.frame import PhaseConstraints
from teleop.task.sequence import TaskSequence
from teleop.task.suture import SutureParams, suture_task

_OPTIONAL = ("band", "reach", "align_deg", "puncture_force")


@dataclass(frozen=True)
class TaskConfig:
    kind: str
    params: SutureParams
    pad: NeedlePadSpec

    def build(self, known: RegisteredPhantom | None = None) -> tuple[TaskSequence, PhaseConstraints]:
        """The phases and their fixtures, aimed at the pad as `known` (the session's registration,
        docs/registration.md) places it; None: at the true pad."""
        pad = self.pad if known is None else self.pad.moved(known.transform)
        return suture_task(pad, self.params)


def parse_task(reader: Reader, value: object, tissues: tuple, segments: int) -> TaskConfig | None:
    """The `task` section (None: absent); `tissues`: the sim's tissue specs; `segments`: the
    script's segment count (the button's segment must be one of them)."""
    if value is None:
        return None
    table = reader.mapping(value, "task", ("kind", "button_segment"), _OPTIONAL)
    kind = reader.enum(table["kind"], "task.kind", ("suture",))
    pads = [t for t in tissues if isinstance(t, NeedlePadSpec)]
    if len(pads) != 1:
        raise reader.fail("task.kind", kind, "a sim with exactly one needle_pad tissue (the suture's points)")
    button = reader.integer(table["button_segment"], "task.button_segment", minimum=0)
    if button >= segments:
        raise reader.fail("task.button_segment", button, f"a segment of the script (0 to {segments - 1})")
    numbers = {
        "band": reader.number(table.get("band", 1e-4), "task.band", positive=True, maximum=0.01, unit="m"),
        "reach": reader.number(table.get("reach", 5e-5), "task.reach", positive=True, maximum=0.01, unit="m"),
        "puncture_force": reader.number(
            table.get("puncture_force", 0.002), "task.puncture_force", positive=True, maximum=10.0, unit="N"
        ),
    }
    if not numbers["band"] >= numbers["reach"]:
        # a stay band narrower than the reach would snap the frame onto its point at the switch
        expected = f"a band at least the reach ({numbers['reach']:g} m)"
        expected += ": the stay fixtures hold what reaching allows"
        raise reader.fail("task.band", numbers["band"], expected)
    align = reader.number(
        table.get("align_deg", 0.5), "task.align_deg", positive=True, maximum=45.0, unit="deg"
    )
    return TaskConfig(kind, SutureParams(button, align=math.radians(align), **numbers), pads[0])


def schema() -> js.Schema:
    """The section's schema (null: no task)."""
    return js.nullable(_schema())


def _schema() -> js.Schema:
    return js.mapping(
        {
            "kind": js.enum(("suture",), "The suture's phases (teleop/task/suture.py)."),
            "button_segment": js.integer(
                minimum=0, note="The script segment at which the button is pressed."
            ),
            "band": js.number(
                positive=True, maximum=0.01, unit="m", note="Default 1e-4; at least the reach."
            ),
            "reach": js.number(positive=True, maximum=0.01, unit="m", note="Default 5e-5."),
            "align_deg": js.number(positive=True, maximum=45.0, unit="deg", note="Default 0.5."),
            "puncture_force": js.number(positive=True, maximum=10.0, unit="N", note="Default 0.002."),
        },
        ("kind", "button_segment"),
    )
