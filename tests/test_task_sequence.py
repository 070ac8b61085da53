"""The task state machine (teleop/task/sequence.py) by hand: each condition kind, the order, one
phase a tick (never skipping), the event text; the suture's phases (teleop/task/suture.py); the
suturing metrics' crossings (teleop/study/metrics_suturing.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.needle import Needle
from teleop.study.metrics_suturing import crossings
from teleop.task.sequence import Aligned, ForceAbove, Phase, Pressed, Reached, TaskSequence, TaskView


def _view(needle=None, position=(0.0, 0.0, 0.0), force=0.0, segment=0.0, rotation=None) -> TaskView:
    view = TaskView(needle)
    pose = np.eye(4)
    pose[:3, 3] = position
    if rotation is not None:
        pose[:3, :3] = rotation
    view.update(pose, force, segment)
    return view


def test_reached_is_a_distance_to_the_frame() -> None:
    needle = Needle()
    # the needle point of the identity pose is its tip-frame offset
    point = needle.point_offset
    condition = Reached("point", point + [0.0, 0.0, 1e-4], 1e-4)
    assert condition.holds(_view(needle))
    assert not Reached("point", point + [0.0, 0.0, 1.01e-4], 1e-4).holds(_view(needle))
    assert Reached("tip", np.array([0.0, 0.0, 0.0]), 1e-9).holds(_view(needle))
    assert condition.describe().startswith("point within 0.1 mm of (")


def test_aligned_reads_the_needle_axis() -> None:
    needle = Needle()  # axis -y in the tip frame
    condition = Aligned(((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)), math.radians(0.5))
    assert condition.holds(_view(needle))
    turn = math.radians(0.6)  # about z: the axis gains an x component sin(0.6 deg) > sin(0.5 deg)
    rotation = np.array(
        [[math.cos(turn), -math.sin(turn), 0], [math.sin(turn), math.cos(turn), 0], [0, 0, 1]]
    )
    assert not condition.holds(_view(needle, rotation=rotation))


def test_force_and_button() -> None:
    assert ForceAbove(0.005).holds(_view(force=0.0051))
    assert not ForceAbove(0.005).holds(_view(force=0.005))  # strictly above
    assert Pressed(3).holds(_view(segment=3.0)) and Pressed(3).holds(_view(segment=4.0))
    assert not Pressed(3).holds(_view(segment=2.0))
    assert ForceAbove(0.005).describe() == "tip force above 5 mN"
    assert Pressed(3).describe() == "button pressed (script segment 3)"


def _sequence() -> TaskSequence:
    return TaskSequence(
        (
            Phase("approach", Reached("tip", np.zeros(3), 1e-4)),
            Phase("puncture", ForceAbove(0.002)),
            Phase("bite", Pressed(2)),
            Phase("done", None),
        )
    )


def test_phases_in_order_one_a_tick_with_their_events() -> None:
    task = _sequence()
    everything = _view(force=1.0, segment=5.0)  # every condition holds at once
    assert (
        task.observe(everything)
        == "task: approach -> puncture (tip within 0.1 mm of (0.00000, 0.00000, 0.00000) m)"
    )
    assert task.index == 1  # one phase, not three: no skipping
    assert task.observe(everything) == "task: puncture -> bite (tip force above 2 mN)"
    assert task.observe(everything) == "task: bite -> done (button pressed (script segment 2))"
    assert task.observe(everything) is None and task.phase.name == "done"  # the last stays


def test_a_condition_not_met_holds_the_phase() -> None:
    task = _sequence()
    far = _view(position=(0.0, 0.0, 0.01), force=1.0, segment=5.0)
    for _ in range(3):
        assert task.observe(far) is None
    assert task.phase.name == "approach"  # the force and the button do not end the approach


@pytest.mark.parametrize(
    "phases, match",
    [
        ((), "at least one"),
        ((Phase("a", None), Phase("b", None)), "every phase but the last"),
        ((Phase("a", ForceAbove(1.0)),), "the last has none"),
        ((Phase("a", ForceAbove(1.0)), Phase("a", None)), "names must differ"),
    ],
)
def test_sequence_refuses_bad_phases(phases, match) -> None:
    with pytest.raises(ValueError, match=match):
        TaskSequence(phases)


def test_crossings_skip_surface_touches_and_interpolate() -> None:
    """Touches at the surface before the dive are not the entry: the last inward crossing before
    the deepest tick is, interpolated to depth 0; the exit is the first outward one after it."""
    depth = np.array([-1.0, 1.0, -1.0, -2.0, 1.0, 3.0, 5.0, 2.0, -2.0, 1.0]) * 1e-4
    points = np.arange(len(depth), dtype=float)[:, None] * np.array([[1.0, 0.0, 0.0]])
    entry, exit_point = crossings(depth, points)
    assert entry == pytest.approx([3.0 + 2.0 / 3.0, 0.0, 0.0])  # -2 -> 1 between ticks 3 and 4
    assert exit_point == pytest.approx([7.5, 0.0, 0.0])  # 2 -> -2 between ticks 7 and 8
    assert crossings(-np.ones(4), np.zeros((4, 3))) == (None, None)
    entry, exit_point = crossings(np.array([-1.0, 1.0, 2.0]), np.zeros((3, 3)))
    assert entry is not None and exit_point is None
