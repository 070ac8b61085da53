"""The suture's phases (seed slides 63-66), built once at session build from the pad's marked
points and the needle (sims/needle_pad_spec.py, core/needle.py).

With e the entry, x the exit, n the pad's outward normal, u = (x - e)/|x - e|, c* and a* the
ideal centre and bite axis (`core.needle.bite_geometry`: the circle of the needle's radius
through e and x in the plane of u and n):

- approach (slide 64, "0"): the needle point moves along the line through e along n, the tool
  rotates about n only; ends when the point is within reach of e;
- yaw (64, "1"): the point stays at e, rotation about n only; ends when the needle's axis is
  within the alignment tolerance of a* itself (a reversed needle, axis -a*, would bite
  backwards: it does not count): the needle plane holds e, x and n;
- pitch (65, "2"): the point stays at e, rotation about a* only; ends when the centre is within
  sqrt(3) band + reach of c*;
- puncture (65, "3": "stay at the point, pushing through, with a force threshold"): the point
  stays on the line through e along t, the ideal circle's tangent at e (t = a* x (e - c*) / r:
  the way the bite moves it), the centre stays at c* and the rotation is about a* only; the
  point may then advance along t only as far as the circle stays within the line's band (the
  circle leaves its tangent by s^2 / 2 r after an arc s): the push, not the bite; ends when
  the tip-force estimate (filtered) is above the threshold for `puncture_ticks` ticks;
- bite (66, "4"): the centre stays at c*, rotation about a* only: the point on the ideal
  circle; ends with the button;
- done: the needle held: the centre at c*, no rotation (the last phase: the operator lets go).

Every switch is snap-free: each phase's end condition and its own fixtures put the frames
within the next phase's bands (the stays' bands hold the reach; the puncture's line band holds
the stay's corner, sqrt(3) band), so the next rows hold at zero motion (tests/test_task_sequence.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.needle import bite_geometry
from sims.needle_pad_spec import NeedlePadSpec
from teleop.controller.constraints import MoveAlongLine, RotateAboutLine, StayOnPoint
from teleop.controller.constraints.frame import HoldOrientation, OnToolPoint, PhaseConstraints
from teleop.task.sequence import Aligned, ForceAbove, Phase, Pressed, Reached, TaskSequence


@dataclass(frozen=True)
class SutureParams:
    """`band` (m): the stay fixtures' tolerance (>= reach); `reach` (m): how near a frame counts
    as at its point; `align` (rad): the needle plane's alignment tolerance; `puncture_force`
    (N): the tip-force estimate that ends the puncture, held `puncture_ticks` ticks;
    `button_segment`: the script segment at which the operator presses the button that ends
    the bite; `rotation_band` (rad per cycle): the rotate-about-line tolerance."""

    button_segment: int
    band: float = 1e-4
    reach: float = 5e-5
    align: float = 0.0087  # rad: 0.5 degree
    puncture_force: float = 0.002
    puncture_ticks: int = 5  # 5 ms at 1 kHz: a run of estimates, not one
    rotation_band: float = 1e-6

    def __post_init__(self) -> None:
        if not self.band >= self.reach > 0.0:
            raise ValueError(f"suture: band {self.band!r} m must be >= reach {self.reach!r} m > 0")


def suture_task(pad: NeedlePadSpec, params: SutureParams) -> tuple[TaskSequence, PhaseConstraints]:
    """The phase machine and the constraint sets of the suture, phase by phase."""
    needle, entry, normal = pad.needle, pad.entry, pad.normal
    center, axis = bite_geometry(needle, entry, pad.exit, normal)
    tangent = np.cross(axis, entry - center) / needle.radius  # the bite's way at e
    point, middle = needle.point_offset, needle.center_offset
    band, turn = params.band, params.rotation_band

    def at_entry(name: str, about: np.ndarray) -> tuple:
        return (
            OnToolPoint(StayOnPoint(f"{name}_stay", entry, band), point, "point"),
            RotateAboutLine(f"{name}_rotate", about, turn),
        )

    # The centre can come no nearer c* than the point is to e (within the stay band per axis):
    # the pitch ends within that plus the reach, and the centre's band holds as much.
    center_reach = math.sqrt(3.0) * band + params.reach

    def about_center(name: str) -> tuple:
        return (
            OnToolPoint(StayOnPoint(f"{name}_stay", center, center_reach), middle, "center"),
            RotateAboutLine(f"{name}_rotate", axis, turn),
        )

    # The line's band is half the reach, so that the point arrives within reach of the entry;
    # the stay bands hold the reach, so that a switch never snaps a frame onto its point.
    line = OnToolPoint(MoveAlongLine("approach_line", entry, normal, 0.5 * params.reach), point, "point")
    sets = [
        (line, RotateAboutLine("approach_rotate", normal, turn)),
        at_entry("yaw", normal),
        at_entry("pitch", axis),
    ]
    # The puncture's line holds the pitch's point (within band per axis of e: sqrt(3) band).
    push = OnToolPoint(MoveAlongLine("puncture_line", entry, tangent, math.sqrt(3.0) * band), point, "point")
    hold = OnToolPoint(StayOnPoint("done_stay", center, center_reach), middle, "center")
    sets += [
        (push, *about_center("puncture")),
        about_center("bite"),
        (hold, HoldOrientation("done_hold", turn)),
    ]
    phases = (
        Phase("approach", Reached("point", entry, params.reach)),
        Phase("yaw", Aligned(axis, params.align)),
        Phase("pitch", Reached("center", center, center_reach)),
        Phase("puncture", ForceAbove(params.puncture_force, params.puncture_ticks)),
        Phase("bite", Pressed(params.button_segment)),
        Phase("done", None),
    )
    return TaskSequence(phases), PhaseConstraints("suture", sets)
