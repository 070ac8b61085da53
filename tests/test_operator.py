"""The human operator (sims/operator.py, sims/plan.py): the plan, the hand impedance, the visual
delay, the closed loop, the force ceiling, the speed-accuracy rule, the segments and their
validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sims.errors import SimConfigError
from sims.operator import HandParams, ScriptedOperator, parse_script
from sims.script import wire_ahead

DT = 1e-3
STILL = {"tremor_amplitude": 0.0, "drift_sigma": 0.0}  # no involuntary motion


def run(operator: ScriptedOperator, ticks: int) -> np.ndarray:
    targets = []
    for _ in range(ticks):
        operator.step(np.zeros(3), np.zeros(3))
        targets.append(operator.plan.position)
    return np.array(targets)


def admittance(
    operator: ScriptedOperator, ticks: int, alpha: float, disturbance=(0.0, 0.0, 0.0)
) -> np.ndarray:
    """A cooperative robot in its simplest form, x_dot = alpha (F_hand + F_disturbance), the eye
    on the tool: the tool's positions."""
    x, v = np.zeros(3), np.zeros(3)
    out = np.empty((ticks, 3))
    for k in range(ticks):
        force = np.array(operator.step(tuple(x), tuple(v), tuple(x))[:3])
        v = alpha * (force + disturbance)
        x = x + v * DT
        out[k] = x
    return out


def test_planned_moves_are_jerk_limited_and_reach_the_goal() -> None:
    params = HandParams(max_velocity=0.01, max_acceleration=0.1, max_jerk=2.0, **STILL)
    script = parse_script([{"move_by": [0.01, 0.0, 0.0]}, {"hold": 0.1}], "s.yaml", np.zeros(3))
    targets = run(ScriptedOperator(script, np.zeros(3), params, seed=0), 3000)
    np.testing.assert_allclose(targets[-1], [0.01, 0, 0], atol=1e-12)
    velocity = np.diff(targets[:, 0]) / DT
    acceleration = np.diff(velocity) / DT
    jerk = np.diff(acceleration) / DT
    assert velocity.max() <= 0.01 + 1e-9
    assert np.abs(acceleration).max() <= 0.1 + 1e-6
    assert np.abs(jerk).max() <= 2.0 * 1.01


def test_hand_is_an_impedance_with_push() -> None:
    params = HandParams(stiffness=200.0, damping=5.0, reaction_delay=0.01, **STILL)
    script = parse_script([{"push": [0.0, 0.0, -0.5], "duration": 0.1}], "s.yaml", np.zeros(3))
    operator = ScriptedOperator(script, np.zeros(3), params, seed=0)
    wrench = operator.step(np.array([0.001, 0.0, 0.0]), np.array([0.01, 0.0, 0.0]))
    np.testing.assert_allclose(wrench[:3], [200.0 * -0.001 + 5.0 * -0.01, 0.0, -0.5])


@pytest.mark.parametrize("delay", [0.1, 0.15, 0.2])
def test_a_step_of_the_tip_is_seen_exactly_the_visual_delay_later(delay: float) -> None:
    operator = ScriptedOperator(
        parse_script([{"hold": 1.0}], "s.yaml", np.zeros(3)),
        np.zeros(3),
        HandParams(visual_delay=delay, **STILL),
        0,
    )
    seen = []
    for k in range(400):
        operator.step((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.001, 0.0, 0.0) if k >= 50 else (0.0, 0.0, 0.0))
        seen.append(operator.seen_tip[0])
    first = int(np.flatnonzero(np.array(seen) > 0)[0])
    assert first - 50 == round(delay / DT)


def test_the_closed_loop_rejects_a_disturbance_the_open_loop_keeps() -> None:
    # A constant force d on the tool: the open-loop hand settles where k (h - x) = -d, off by
    # d / k; the hand that corrects what it sees integrates the error out.
    k, d, alpha = 200.0, 0.1, 0.004
    script = parse_script([{"hold": 30.0}], "s.yaml", np.zeros(3))
    errors = {}
    for gain in (0.0, 0.5):
        params = HandParams(stiffness=k, correction_gain=gain, **STILL)
        x = admittance(ScriptedOperator(script, np.zeros(3), params, 0), 30000, alpha, (d, 0.0, 0.0))
        errors[gain] = abs(x[-1, 0])
    assert errors[0.0] == pytest.approx(d / k, rel=1e-6)
    assert errors[0.5] < 0.01 * d / k


def test_the_closed_loop_follows_a_moving_plan_the_open_loop_lags() -> None:
    # x_dot = alpha k (h - x): an open loop lags a plan at v by v / (alpha k); the integrator
    # of the seen error takes the lag out.
    k, alpha, v = 200.0, 0.004, 0.001
    script = parse_script([{"move_by": [0.03, 0.0, 0.0], "speed": v}], "s.yaml", np.zeros(3))
    lags = {}
    for gain in (0.0, 0.5):
        params = HandParams(stiffness=k, damping=0.0, correction_gain=gain, **STILL)
        operator = ScriptedOperator(script, np.zeros(3), params, 0)
        x = admittance(operator, 25000, alpha)
        lags[gain] = operator.plan.position[0] - x[-1, 0]  # the plan cruises at v
    # the hand aims reaction_delay behind the plan, and the tool lags the hand by v / (alpha k)
    assert lags[0.0] == pytest.approx(v / (alpha * k) + v * HandParams().reaction_delay, rel=0.01)
    assert abs(lags[0.5]) < 0.05 * lags[0.0]


def test_the_ceiling_counts_its_ticks_and_the_correction_does_not_wind_up() -> None:
    params = HandParams(force_ceiling=0.5, **STILL)
    script = parse_script(
        [{"move_by": [0.01, 0.0, 0.0], "speed": 0.005}, {"hold": 2.0}], "s.yaml", np.zeros(3)
    )
    operator = ScriptedOperator(script, np.zeros(3), params, 0)
    forces = [math.hypot(*operator.step((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))[:3]) for _ in range(4000)]
    bound = np.isclose(forces, 0.5, rtol=1e-12)
    assert max(forces) <= 0.5 * (1 + 1e-12)
    assert operator.ceiling_ticks == int(bound.sum()) > 0
    assert operator.ceiling_episodes == int(np.sum(np.diff(np.r_[0, bound.astype(int)]) == 1))
    # the tool never moved (held at 0): the correction integrated only while the force was
    # under the ceiling, not for the seconds it bound
    assert np.linalg.norm(operator.correction) < 0.5 / params.stiffness + params.correction_speed * 0.2


@settings(max_examples=60, deadline=None)
@given(
    ceiling=st.floats(0.01, 5.0),
    stiffness=st.floats(0.0, 1e4),
    damping=st.floats(0.0, 1e3),
    handle=st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3),
    velocity=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    push=st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3),
    seed=st.integers(0, 2**16),
)
def test_the_hand_force_never_exceeds_its_ceiling(
    ceiling, stiffness, damping, handle, velocity, push, seed
) -> None:
    params = HandParams(force_ceiling=ceiling, stiffness=stiffness, damping=damping)
    script = parse_script(
        [{"push": push, "duration": 0.05}, {"move_by": [0.01, 0.0, 0.0], "speed": 0.01}],
        "s.yaml",
        np.zeros(3),
    )
    operator = ScriptedOperator(script, np.zeros(3), params, seed)
    over = 0
    for k in range(100):
        where = tuple(h * (k % 7) / 7 for h in handle)
        fx, fy, fz, *torque = operator.step(where, tuple(velocity), where)
        size = math.sqrt(fx * fx + fy * fy + fz * fz)
        assert size <= ceiling * (1 + 1e-12) and torque == [0.0, 0.0, 0.0]
        over += size >= ceiling * (1 - 1e-12)
    assert operator.ceiling_ticks == over


def _cruise(accuracy_on: bool, offset: float) -> float:
    """The plan's speed (m/s) over the last second of 3 s along a 20 mm trace_path at 5 mm/s,
    the tip always seen `offset` m off the plan."""
    params = HandParams(speed_accuracy=accuracy_on, accuracy=0.001, max_velocity=0.01, **STILL)
    script = parse_script([{"trace_path": [[0.02, 0.0, 0.0]], "speed": 0.005}], "s.yaml", np.zeros(3))
    operator = ScriptedOperator(script, np.zeros(3), params, 0)
    progress = []
    for _ in range(3000):
        x, y, z = operator.plan.position
        operator.step((x, y, z), (0.0, 0.0, 0.0), (x, y + offset, z))
        progress.append(operator.plan.position[0])
    return (progress[-1] - progress[-1001]) / 1.0


@pytest.mark.parametrize(("offset", "factor"), [(0.0, 1.0), (0.001, 0.5), (0.003, 0.25)])
def test_the_speed_accuracy_rule_slows_progress_as_the_seen_error_grows(offset: float, factor: float) -> None:
    # speed v / (1 + |e| / accuracy): an error of one accuracy halves it, three quarter it;
    # switched off, the full speed whatever the error.
    assert _cruise(True, offset) == pytest.approx(0.005 * factor, rel=1e-9)
    assert _cruise(False, offset) == pytest.approx(0.005, rel=1e-9)


def test_a_peel_ends_when_the_seen_tip_has_moved_its_distance() -> None:
    script = parse_script(
        [{"peel": [1.0, 0.0, 0.0], "distance": 0.002, "speed": 0.001}, {"hold": 5.0}], "s.yaml", np.zeros(3)
    )
    params = HandParams(**STILL)
    operator = ScriptedOperator(script, np.zeros(3), params, 0)
    x, v = np.zeros(3), np.zeros(3)
    seen, index = [], []
    for _ in range(8000):
        force = np.array(operator.step(tuple(x), tuple(v), tuple(x))[:3])
        v = 0.004 * force
        x = x + v * DT
        seen.append(operator.seen_tip[0])
        index.append(operator.plan.index)
    end = index.index(1)  # the tick the peel ended: the first the seen tip was 2 mm along
    assert seen[end] >= 0.002 > seen[end - 1]
    blocked = ScriptedOperator(script, np.zeros(3), params, 0)
    for _ in range(8000):
        blocked.step((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # the tip never moves
    assert blocked.plan.index == 0  # it pulls on: the seen tip has not moved


def test_trace_path_follows_its_polyline_at_its_speed() -> None:
    points = [[0.01, 0.0, 0.0], [0.01, 0.01, 0.0]]
    script = parse_script([{"trace_path": points, "speed": 0.004}], "s.yaml", np.zeros(3))
    operator = ScriptedOperator(script, np.zeros(3), HandParams(speed_accuracy=False, **STILL), 0)
    path = run(operator, 7000)
    speeds = np.linalg.norm(np.diff(path, axis=0), axis=1) / DT
    assert speeds.max() <= 0.004 * (1 + 1e-9)
    np.testing.assert_allclose(path[-1], points[-1], atol=1e-12)
    on_path = (np.abs(path[:, 1]) < 1e-12) | (np.abs(path[:, 0] - 0.01) < 1e-12)
    assert on_path.all()  # on one leg or the other throughout


def test_the_wire_is_traced_from_its_point_nearest_the_hand_for_its_length() -> None:
    wire = np.array([[-0.01, 0.0, 0.0], [0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.01, 0.01, 0.0]])
    ahead = wire_ahead(wire, np.array([-0.002, 0.001, 0.0]), 0.015)
    np.testing.assert_allclose(ahead[0], [-0.002, 0.0, 0.0], atol=1e-15)  # its foot on the wire
    np.testing.assert_allclose(ahead[-1], [0.01, 0.003, 0.0], atol=1e-15)  # 15 mm along
    assert np.linalg.norm(np.diff(ahead, axis=0), axis=1).sum() == pytest.approx(0.015)
    np.testing.assert_allclose(wire_ahead(wire, np.array([0.0, 0.0, 0.0]), None)[-1], wire[-1])
    geometry = {"vertices": np.array([[0.0, 0.0, -1.0]]), "wire": wire}
    script = parse_script([{"trace_path": "wire", "length": 0.005}], "s.yaml", np.zeros(3), geometry=geometry)
    np.testing.assert_allclose(script[0].points[-1], [0.005, 0.0, 0.0], atol=1e-15)


@pytest.mark.parametrize(
    ("entry", "key"),
    [
        ({"walk": 1.0}, "operator.script[0]"),
        ({"hold": -1.0}, "operator.script[0].hold"),
        ({"move_by": [0, 0]}, "operator.script[0].move_by"),
        ({"move_by": [0, 0, 0.01], "speed": 0}, "operator.script[0].speed"),
        ({"peel": [0, 0, 0], "distance": 0.01}, "operator.script[0].peel"),
        ({"peel": [0, 0, 1]}, "operator.script[0].distance"),
        ({"peel": [0, 0, 1], "distance": 0.0}, "operator.script[0].distance"),
        ({"hold": 1.0, "speed": 2.0}, "operator.script[0].speed"),
        ({"approach": [0, 0, 3.0]}, "operator.script[0].approach"),
        ({"approach": [0, 0, 0.01], "distance": 0.01}, "operator.script[0].distance"),
        ({"trace_path": "wires"}, "operator.script[0].trace_path"),
        ({"trace_path": []}, "operator.script[0].trace_path"),
        ({"trace_path": [[0, 0, 0.01]], "offset": 0.001}, "operator.script[0].trace_path"),
        ({"trace_path": "wire", "offset": 0.5}, "operator.script[0].offset"),
        ({"trace_path": "wire", "length": -0.01}, "operator.script[0].length"),
        ({"trace_path": [[0, 0, 0.01], [0, 0]]}, "operator.script[0].trace_path[1]"),
    ],
)
def test_script_errors_name_the_key(entry: dict, key: str) -> None:
    with pytest.raises(SimConfigError) as raised:
        parse_script([entry], "s.yaml", np.zeros(3))
    assert raised.value.key == key


def test_a_wire_needs_a_phantom() -> None:
    with pytest.raises(Exception, match=r"trace_path: wire needs a phantom"):
        parse_script([{"trace_path": "wire"}], "s.yaml", np.zeros(3))


def test_the_segment_value_follows_the_script_and_its_kinds_index_it() -> None:
    """`operator/segment`: the current segment's index each tick, the number of segments once the
    script is over; `Script.segment_kinds` gives a follow's points a segment each."""
    from core.config import Reader
    from sims.script import read_script

    entries = [{"hold": 0.005}, {"follow": [[0.001, 0.0, 0.0], [0.002, 0.0, 0.0]]}, {"hold": 0.003}]
    script = read_script(Reader("s.yaml"), entries)
    assert script.segment_kinds == ("hold", "follow", "follow", "hold")
    operator = ScriptedOperator(script.place(np.zeros(3)), np.zeros(3), HandParams(**STILL), 0)
    values = []
    for _ in range(3000):
        operator.step(np.zeros(3), np.zeros(3))
        values.append(operator.plan.segment_value)
    values = np.array(values)
    assert values[0] == 0.0 and values[-1] == 4.0  # 4 segments, over
    assert np.all(np.diff(values) >= 0.0) and set(values) == {0.0, 1.0, 2.0, 3.0, 4.0}
    # the hold of 5 ms: advanced at ticks 0..4, it ends on the 5th tick (its 5 ticks seen: 5)
    assert np.count_nonzero(values == 0.0) == 5 and np.count_nonzero(values == 3.0) == 3


def _update_reference(segments, start: np.ndarray, params: HandParams, slows: list[float]) -> list:
    """The plan's positions and velocities, a tick a `slows` factor, with ruckig's own `update`
    each tick (its input compared, its output passed back): what `Plan` samples with `at_time`.
    Moves and paths only; a path's speed limit re-set as `Plan` does (`_RETUNE`)."""
    from ruckig import InputParameter, OutputParameter, Result, Ruckig

    from sims.plan import _RETUNE, Plan

    plan = Plan(segments, start, params, DT)  # for its geometry of each path
    position, velocity, out = tuple(start.tolist()), (0.0, 0.0, 0.0), []
    moves, move_in, move_out = Ruckig(3, DT), InputParameter(3), OutputParameter(3)
    move_in.current_acceleration = [0.0, 0.0, 0.0]
    arc, arc_out = Ruckig(1, DT), OutputParameter(1)
    for index, segment in enumerate(segments):
        plan.index, plan.position, plan.velocity = index, position, velocity
        plan._begin()  # sets the path's input (arc_in is Plan's own)
        if segment.kind == "move":
            move_in.current_position, move_in.current_velocity = list(position), list(velocity)
            move_in.target_position, move_in.target_velocity = segment.target.tolist(), [0.0] * 3
            move_in.target_acceleration = [0.0] * 3
            move_in.max_velocity = [params.speed(segment.speed)] * 3
            move_in.max_acceleration, move_in.max_jerk = [params.max_acceleration] * 3, [params.max_jerk] * 3
        result = Result.Working
        while result == Result.Working and len(out) < len(slows):
            if segment.kind == "move":
                result = moves.update(move_in, move_out)
                position, velocity = tuple(move_out.new_position), tuple(move_out.new_velocity)
                move_out.pass_to_input(move_in)
            else:
                limit = plan._path_speed * slows[len(out)]
                if abs(limit - plan._limit) > _RETUNE * plan._path_speed:
                    plan._limit = limit
                    plan._arc_in.max_velocity = [limit]
                result = arc.update(plan._arc_in, arc_out)
                (s,), (speed,) = arc_out.new_position, arc_out.new_velocity
                arc_out.pass_to_input(plan._arc_in)
                position, velocity = plan._at(s, speed)
            out.append((position, velocity))
    return out


def test_the_plan_samples_the_very_trajectories_of_ruckigs_update() -> None:
    """Bit for bit, with a speed-accuracy factor that re-plans the path now and then."""
    points = [[0.012, 0.003, -0.002], [0.012, 0.013, 0.001], [0.0, 0.013, 0.001]]
    entries = [{"move_by": [0.01, 0.003, -0.002], "speed": 0.004}, {"trace_path": points, "speed": 0.003}]
    entries.append({"move_by": [0.0, -0.004, 0.002]})
    script = parse_script(entries, "s.yaml", np.zeros(3))
    params = HandParams(**STILL)
    slows = (0.55 + 0.45 * np.cos(np.arange(20000) * 0.002) ** 2).tolist()
    reference = _update_reference(script, np.zeros(3), params, slows)
    from sims.plan import Plan

    plan, sampled = Plan(script, np.zeros(3), params, DT), []
    for slow in slows[: len(reference)]:
        plan.advance(slow, (0.0, 0.0, 0.0))
        sampled.append((plan.position, plan.velocity))
    assert plan.finished and len(reference) < len(slows)  # every segment ran to its end
    assert sampled[:-1] == reference[:-1]
    assert sampled[-1] == (reference[-1][0], (0.0, 0.0, 0.0))  # the script over: the plan still
