"""The task state machine (teleop/task/sequence.py) by hand: each condition kind, the order, one
phase a tick (never skipping), the event text; the suture's phases (teleop/task/suture.py); the
suturing metrics' crossings (teleop/study/metrics_suturing.py)."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from core.needle import Needle, bite_geometry
from teleop.controller.constraints.frame import PhaseConstraints
from teleop.session.config import load_session
from teleop.study.metrics_suturing import crossings
from teleop.task.sequence import Aligned, ForceAbove, Phase, Pressed, Reached, TaskSequence, TaskView
from teleop.task.suture import SutureParams, suture_task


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


def test_aligned_reads_the_needle_axis_with_its_sign() -> None:
    """The needle's axis (-y in the tip frame) against the target -y: within 0.5 degree holds
    (axis . target >= cos 0.5 deg), 0.6 degree does not, and the reversed needle (+y: the
    identity pose against the target +y's opposite) never does, though it is across the same
    directions."""
    needle = Needle()  # axis -y in the tip frame
    condition = Aligned((0.0, -1.0, 0.0), math.radians(0.5))
    assert condition.holds(_view(needle))
    for degrees, holds in ((0.49, True), (0.6, False)):
        turn = math.radians(degrees)  # about z: the axis turns by `degrees` off -y
        rotation = np.array(
            [[math.cos(turn), -math.sin(turn), 0], [math.sin(turn), math.cos(turn), 0], [0, 0, 1]]
        )
        assert condition.holds(_view(needle, rotation=rotation)) is holds
    reversed_needle = Needle(axis=(0.0, 1.0, 0.0))  # across x and z as well: abs() would accept it
    assert not condition.holds(_view(reversed_needle))
    assert Aligned((0.0, 1.0, 0.0), math.radians(0.5)).holds(_view(reversed_needle))
    assert condition.describe() == "needle axis within 0.5 deg of (0.0000, -1.0000, 0.0000)"
    with pytest.raises(ValueError, match="unit 3-vector"):
        Aligned((0.0, 2.0, 0.0), 0.01)


def test_force_needs_a_run_of_ticks_above() -> None:
    """ForceAbove(2 mN, 3 ticks): a spike of 2 ticks restarts the run; the third consecutive
    tick above holds."""
    condition = ForceAbove(0.002, 3)
    forces = [0.003, 0.003, 0.001, 0.003, 0.003, 0.003]
    assert [condition.holds(_view(force=f)) for f in forces] == [False, False, False, False, False, True]
    assert condition.describe() == "tip force above 2 mN for 3 ticks"
    with pytest.raises(ValueError, match="ticks"):
        ForceAbove(0.002, 0)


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
    """Touches at the surface before the dive are not the entry: the inside interval holding
    the first tick deeper than the dive (2.5e-4 m: tick 5) begins between ticks 3 and 4
    (-2 -> 1: 3 + 2/3) and ends between 7 and 8 (2 -> -2: 7.5)."""
    depth = np.array([-1.0, 1.0, -1.0, -2.0, 1.0, 3.0, 5.0, 2.0, -2.0, 1.0]) * 1e-4
    points = np.arange(len(depth), dtype=float)[:, None] * np.array([[1.0, 0.0, 0.0]])
    entry, exit_point = crossings(depth, points, 2.5e-4)
    assert entry == pytest.approx([3.0 + 2.0 / 3.0, 0.0, 0.0])
    assert exit_point == pytest.approx([7.5, 0.0, 0.0])
    assert crossings(-np.ones(4), np.zeros((4, 3)), 0.0) == (None, None)
    assert crossings(np.full(4, 2e-4), np.zeros((4, 3)), 1e-4) == (None, None)  # inside throughout
    entry, exit_point = crossings(np.array([-1.0, 1.0, 2.0]), np.arange(9.0).reshape(3, 3), 0.5)
    assert entry == pytest.approx([1.5, 2.5, 3.5]) and exit_point is None  # -1 -> 1: halfway


def test_crossings_anchor_on_the_first_dive_not_a_deeper_redive() -> None:
    """A dive (ticks 1-3, 4e-4 deep) out, then a deeper re-dive (ticks 6-8, 6e-4): the bite is
    the first. Entry -1 -> 2 between ticks 0 and 1 (1/3), exit 2 -> -1 between 3 and 4 (3 + 2/3);
    the deepest tick would have given the re-dive's entry 5 + 1/4."""
    depth = np.array([-1.0, 2.0, 4.0, 2.0, -1.0, -1.0, 3.0, 6.0, 3.0, -2.0]) * 1e-4
    points = np.arange(len(depth), dtype=float)[:, None] * np.array([[1.0, 0.0, 0.0]])
    entry, exit_point = crossings(depth, points, 3e-4)
    assert entry == pytest.approx([1.0 / 3.0, 0.0, 0.0])
    assert exit_point == pytest.approx([3.0 + 2.0 / 3.0, 0.0, 0.0])


def test_crossings_never_interpolate_across_a_gap() -> None:
    """A NaN row between the touch (tick 0) and the dive: the entry is hidden (None), not the
    -1 -> 2 of ticks 0 and 2 joined (which gives 2/3); the exit 2 -> -1 between ticks 4 and 5
    (4 + 2/3) stands. A gap right after the dive hides the exit the same way."""
    depth = np.array([-1.0, np.nan, 2.0, 4.0, 2.0, -1.0]) * 1e-4
    points = np.arange(len(depth), dtype=float)[:, None] * np.array([[1.0, 0.0, 0.0]])
    entry, exit_point = crossings(depth, points, 3e-4)
    assert entry is None and exit_point == pytest.approx([4.0 + 2.0 / 3.0, 0.0, 0.0])
    entry, exit_point = crossings(np.array([-1.0, 2.0, 4.0, np.nan, -1.0]) * 1e-4, points[:5], 3e-4)
    assert entry == pytest.approx([1.0 / 3.0, 0.0, 0.0]) and exit_point is None


# --- the suture's phases (teleop/task/suture.py) -----------------------------------------------

FIXTURES = Path(__file__).resolve().parents[1] / "configs" / "sessions" / "suturing_fixtures.yaml"


@pytest.fixture(scope="module")
def pad():
    return load_session(FIXTURES).task.pad


def _rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def _ideal_rotation(needle: Needle, center: np.ndarray, axis: np.ndarray, entry: np.ndarray) -> np.ndarray:
    """The tip rotation that puts the needle's axis on `axis` and its point at `entry` from a
    centre at `center`: the frames (n, d / r, n x d / r) of the needle and of the world."""
    n_tip, d_tip = np.asarray(needle.axis, dtype=float), needle.point_offset - needle.center_offset
    d_world = entry - center
    tip = np.column_stack((n_tip, d_tip / needle.radius, np.cross(n_tip, d_tip) / needle.radius))
    world = np.column_stack((axis, d_world / needle.radius, np.cross(axis, d_world) / needle.radius))
    return world @ tip.T


def _satisfied(phases: PhaseConstraints, index: int, state) -> bool:
    """Phase `index`'s rows hold at zero motion: 0 >= h on every row (1e-12 m of rounding)."""
    phases.select(index)
    coefficients, bound = np.zeros((phases.row_count, 6)), np.zeros(phases.row_count)
    k = phases.write(state, coefficients, bound)
    return bool(np.all(bound[:k] <= 1e-12))


def _samples(needle, center, axis, entry, rng, count: int):
    """Poses near the ideal one at the entry: turned by up to 0.04 rad about a random axis and
    -0.3 to 1.5 rad about the bite's, their point within 3e-4 m (per axis) of the entry or
    their centre within 3e-4 m of c* (half each)."""
    ideal = _ideal_rotation(needle, center, axis, entry)
    for i in range(count):
        w = rng.normal(size=3)
        turn = _rodrigues(w / np.linalg.norm(w), rng.uniform(0.0, 0.04))
        bite = _rodrigues(axis, rng.uniform(-0.3, 1.5) if i % 2 else rng.uniform(-0.02, 0.02))
        rotation = bite @ turn @ ideal
        offset = rng.uniform(-3e-4, 3e-4, 3) * rng.choice([0.1, 0.3, 1.0])
        if i % 2:  # centre-anchored
            position = center + offset - rotation @ needle.center_offset
        else:
            position = entry + offset - rotation @ needle.point_offset
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = rotation, position
        yield SimpleNamespace(tip_rotation=rotation, tip_position=position, tip_pose=pose)


def test_a_switch_never_snaps(pad) -> None:
    """Every sampled state inside phase i's fixtures (its rows hold at zero motion) that meets
    phase i's end condition satisfies phase i+1's rows at zero motion: the switch asks no jump.
    The force and the button are not geometric: inside the fixtures suffices."""
    for params in (SutureParams(16), SutureParams(16, band=1e-4, reach=1e-4)):
        task, phases = suture_task(pad, params)
        center, axis = bite_geometry(pad.needle, pad.entry, pad.exit, pad.normal)
        rng = np.random.default_rng(11)
        switched = [0] * (len(task.phases) - 1)
        for state in _samples(pad.needle, center, axis, pad.entry, rng, 1500):
            view = TaskView(pad.needle)
            view.update(state.tip_pose, 0.0, 0.0)
            for i, phase in enumerate(task.phases[:-1]):
                geometric = isinstance(phase.until, Reached | Aligned)
                if not _satisfied(phases, i, state) or (geometric and not phase.until.holds(view)):
                    continue
                switched[i] += 1
                assert _satisfied(phases, i + 1, state), (phase.name, state.tip_position)
        assert min(switched) >= 20, switched  # every transition was sampled


def test_puncture_has_its_own_rows_and_waits_for_the_force(pad) -> None:
    """The puncture's fixtures are the bite's plus the point on the tangent line at e (not the
    bite's set); `done` holds the rotation (not the bite's either). The puncture ends on the 5th
    consecutive tick above the threshold, not on one reading."""
    task, phases = suture_task(pad, SutureParams(16, puncture_force=0.005))
    labels = []
    for i in range(len(task.phases)):
        phases.select(i)
        labels.append(phases.labels())
    names = [p.name for p in task.phases]
    puncture, bite, done = (labels[names.index(n)] for n in ("puncture", "bite", "done"))
    assert puncture[:4] == tuple(f"puncture_line[{a}]@point" for a in ("u>=", "v>=", "u<=", "v<="))
    assert len(puncture) == len(bite) + 4 and len(done) == 6 + 6 and len(bite) == 6 + 4
    assert done[6:] == tuple(f"done_hold[{a}]" for a in ("x>=", "y>=", "z>=", "x<=", "y<=", "z<="))
    task.index = names.index("puncture")
    view = TaskView(pad.needle)
    for tick, force in enumerate([0.006, 0.006, 0.004, 0.006, 0.006, 0.006, 0.006, 0.006]):
        view.update(np.eye(4), force, 0.0)
        text = task.observe(view)
        assert (text is not None) is (tick == 7)  # the run restarts at the 4 mN tick
    assert task.phase.name == "bite"
