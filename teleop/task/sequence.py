"""A task as a sequence of phases (seed slides 63-66: select the points, align, puncture, bite),
each with its own constraint set and the condition that ends it.

Conditions read a `TaskView` of the tick: the tool's frames (world, m), the needle's axis, the
sensed tip force and the operator's script segment. Kinds:
- `Reached(frame, point, tolerance)`: the frame within `tolerance` m of `point`;
- `Aligned(directions, tolerance)`: the needle's axis perpendicular to each direction within
  `tolerance` rad (the needle plane then contains them);
- `ForceAbove(threshold)`: the sensed tip force's norm above `threshold` N;
- `Pressed(segment)`: the operator's button, pressed when its script reaches segment `segment`
  (0-based; `operator/segment`).

`TaskSequence.observe(view)` moves to the next phase when the current one's condition holds: at
most one phase a tick, in order, never skipping one; the last phase has no condition.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from core.needle import Needle


class TaskView:
    """What the conditions see this tick; `update` in place (no allocation beyond numpy's)."""

    def __init__(self, needle: Needle | None) -> None:
        self.needle = needle
        self.tip_pose = np.eye(4)
        self.force = 0.0  # N: |sensed tip force|
        self.segment = 0.0  # the operator's script segment (`operator/segment`)

    def update(self, tip_pose: np.ndarray, force: float, segment: float) -> None:
        self.tip_pose, self.force, self.segment = tip_pose, force, segment

    def frame(self, name: str) -> np.ndarray:
        """World position (m) of a tool frame: `tip`, or the needle's `center` or `point`."""
        if name == "tip" or self.needle is None:
            return self.tip_pose[:3, 3]
        return self.needle.world_point(self.tip_pose, name)

    def axis(self) -> np.ndarray:
        """The needle's axis (world), or the tool axis without a needle."""
        if self.needle is None:
            return self.tip_pose[:3, 2]
        return self.needle.world_axis(self.tip_pose)


class Condition:
    def holds(self, view: TaskView) -> bool:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError


@dataclass(frozen=True)
class Reached(Condition):
    frame: str
    point: np.ndarray
    tolerance: float

    def holds(self, view: TaskView) -> bool:
        offset = view.frame(self.frame) - self.point
        return math.sqrt(float(offset @ offset)) <= self.tolerance

    def describe(self) -> str:
        x, y, z = np.asarray(self.point).tolist()
        return f"{self.frame} within {self.tolerance * 1e3:g} mm of ({x:.5f}, {y:.5f}, {z:.5f}) m"


@dataclass(frozen=True)
class Aligned(Condition):
    directions: tuple[tuple[float, float, float], ...]
    tolerance: float

    def holds(self, view: TaskView) -> bool:
        axis, limit = view.axis(), math.sin(self.tolerance)
        return all(abs(float(axis @ d)) <= limit for d in np.asarray(self.directions, dtype=float))

    def describe(self) -> str:
        degrees = math.degrees(self.tolerance)
        return f"needle axis across the entry-exit line and the normal within {degrees:g} deg"


@dataclass(frozen=True)
class ForceAbove(Condition):
    threshold: float

    def holds(self, view: TaskView) -> bool:
        return view.force > self.threshold

    def describe(self) -> str:
        return f"tip force above {self.threshold * 1e3:g} mN"


@dataclass(frozen=True)
class Pressed(Condition):
    segment: int

    def holds(self, view: TaskView) -> bool:
        return view.segment >= self.segment

    def describe(self) -> str:
        return f"button pressed (script segment {self.segment})"


@dataclass(frozen=True)
class Phase:
    """A named phase: its constraints' index in the task's `PhaseConstraints` is its own; it
    ends when `until` holds (None: the last phase)."""

    name: str
    until: Condition | None


class TaskSequence:
    """The phase state machine: `index` the current phase."""

    def __init__(self, phases: Sequence[Phase]) -> None:
        self.phases = tuple(phases)
        if not self.phases:
            raise ValueError("task: expected at least one phase")
        if any(p.until is None for p in self.phases[:-1]) or self.phases[-1].until is not None:
            raise ValueError("task: every phase but the last needs a condition; the last has none")
        names = [p.name for p in self.phases]
        if len(set(names)) != len(names):
            raise ValueError(f"task: phase names must differ, got {names}")
        self.index = 0

    @property
    def phase(self) -> Phase:
        return self.phases[self.index]

    def observe(self, view: TaskView) -> str | None:
        """The change's event text when the current phase's condition holds (the sequence then
        is in the next phase), else None."""
        until = self.phases[self.index].until
        if until is None or not until.holds(view):
            return None
        self.index += 1
        return f"task: {self.phases[self.index - 1].name} -> {self.phase.name} ({until.describe()})"
