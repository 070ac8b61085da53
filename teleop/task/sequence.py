"""A task as a sequence of phases (seed slides 63-66: select the points, align, puncture, bite),
each with its own constraint set and the condition that ends it.

Conditions read a `TaskView` of the tick: the tool's frames (world, m), the needle's axis, the
tip-force estimate (the scaler's filtered force: not one noisy reading) and the operator's script
segment. Kinds:
- `Reached(frame, point, tolerance)`: the frame within `tolerance` m of `point`;
- `Aligned(target, tolerance)`: the needle's axis within `tolerance` rad of the signed unit
  `target` (axis . target >= cos(tolerance)): the needle plane then holds the points, and the
  needle faces the way the bite turns (a reversed needle, axis = -target, does not count);
- `ForceAbove(threshold, ticks)`: the tip-force estimate's norm above `threshold` N on `ticks`
  consecutive observations (a plain class: it counts them);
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
        self.force = 0.0  # N: |the tip-force estimate| (the scaler's filtered force)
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


class Aligned(Condition):
    """The needle's axis within `tolerance` rad of the signed unit `target` (world)."""

    def __init__(self, target: Sequence[float], tolerance: float) -> None:
        target = np.asarray(target, dtype=float)
        if target.shape != (3,) or not abs(float(np.linalg.norm(target)) - 1.0) <= 1e-9:
            raise ValueError(f"Aligned: target {target.tolist()!r}: expected a unit 3-vector")
        if not 0.0 < tolerance < math.pi:
            raise ValueError(f"Aligned: tolerance {tolerance!r} rad: expected (0, pi)")
        self.target, self.tolerance = tuple(target.tolist()), float(tolerance)
        self._target, self._cosine = target, math.cos(tolerance)  # once, not per tick

    def holds(self, view: TaskView) -> bool:
        return float(view.axis() @ self._target) >= self._cosine

    def describe(self) -> str:
        x, y, z = self.target
        return f"needle axis within {math.degrees(self.tolerance):g} deg of ({x:.4f}, {y:.4f}, {z:.4f})"


class ForceAbove(Condition):
    """The tip-force estimate above `threshold` N on `ticks` consecutive observations (its run
    restarts at a tick at or below)."""

    def __init__(self, threshold: float, ticks: int = 1) -> None:
        if not threshold > 0.0 or isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 1:
            raise ValueError(f"ForceAbove: threshold {threshold!r} N > 0 and ticks {ticks!r} >= 1 expected")
        self.threshold, self.ticks = threshold, ticks
        self.run = 0  # consecutive observations above

    def holds(self, view: TaskView) -> bool:
        self.run = self.run + 1 if view.force > self.threshold else 0
        return self.run >= self.ticks

    def describe(self) -> str:
        more = "" if self.ticks == 1 else f" for {self.ticks} ticks"
        return f"tip force above {self.threshold * 1e3:g} mN{more}"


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

    @property
    def completed(self) -> bool:
        """Whether the sequence is in its last phase."""
        return self.index == len(self.phases) - 1

    def unmet(self) -> str | None:
        """The warning text of a sequence stopped short of its last phase (None: completed)."""
        until = self.phase.until
        if until is None:
            return None
        return f"task: stopped in phase {self.phase.name!r}, its condition unmet: {until.describe()}"


def task_figures(task: TaskSequence | None) -> dict[str, str | bool | None]:
    """The run summary's `task_phase` (the final phase's name) and `task_completed` (whether it
    is the last phase); null without a task."""
    if task is None:
        return {"task_phase": None, "task_completed": None}
    return {"task_phase": task.phase.name, "task_completed": task.completed}
