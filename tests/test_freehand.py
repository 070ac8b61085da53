"""Freehand mode (issue 14, docs/freehand.md): the free tool held by the hand against hand-computed
statics and dynamics, the grip's kernel against scipy, the session's trace and summary, and the
configurations the reader and the admission refuse."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import session_variant
from hypothesis import given
from hypothesis import strategies as st
from rerun.chunk import RrdReader
from scipy.spatial.transform import Rotation

from core.config import ConfigError
from sims.freehand_tool import FreehandTool, grip_inertia, tool_mass
from sims.grip import GripParams, rotation_error, rotation_error_reference, sampled_margin
from sims.operator import HandParams, ScriptedOperator, Segment
from sims.sensor import SensorModel, SensorParams
from sims.slave import SlaveSide
from sims.tissue import Tissue
from sims.urdf import DEFAULT_TOOL
from sims.world import World
from teleop.session import load_session, run_session
from teleop.trace import read_trace

G = 9.81
# A hand that only holds: no tremor, no drift, no correction of what it sees (open loop).
STILL = HandParams(tremor_amplitude=0.0, reaction_delay=0.0, drift_sigma=0.0, correction_gain=0.0)


class ConstantForce(Tissue):
    """A tissue stub: the same force on the tool (N, world) wherever the tip is."""

    def __init__(self, force: tuple[float, float, float]) -> None:
        self.force = force

    def force_at(self, tip, velocity, dt):
        return self.force


def _held(grip: GripParams, hand: HandParams = STILL, tissue=None, seconds: float = 2.0):
    """A free tool held still for `seconds` by a hand at its start: (world, tool, side, start
    grip position)."""
    world = World()
    tool = FreehandTool(world, DEFAULT_TOOL, grip)
    exact = SensorParams.isotropic(noise=0.0)
    side = SlaveSide(world, tool, tissue, SensorModel(exact, 0, 0.001), SensorModel(exact, 1, 0.001))
    start = np.array(tool.grip_xyz())
    operator = ScriptedOperator([Segment("hold", duration=1e3)], start, hand, 0)
    for _ in range(round(seconds / 0.001)):
        side.step(operator.step(tool.grip_xyz(), tool.grip_velocity()))
    return world, tool, side, start


@pytest.mark.parametrize("support", [0.0, 0.5, 1.0])
def test_a_held_tool_at_rest_sags_by_the_weight_it_leaves_to_the_hand_over_its_stiffness(
    support: float,
) -> None:
    world, tool, _, start = _held(GripParams(weight_support=support))
    sag = (1.0 - support) * tool_mass(DEFAULT_TOOL) * G / STILL.stiffness  # 2.5 mm with no support
    try:
        dx, dy, dz = np.array(tool.grip_xyz()) - start
        assert dz == pytest.approx(-sag, abs=1e-7)
        assert abs(dx) < 1e-9 and abs(dy) < 1e-9
        assert np.linalg.norm(tool.grip_velocity()) < 1e-6  # at rest: it stays put
        assert np.allclose(tool.tip_quaternion(), (1.0, 0.0, 0.0, 0.0), atol=1e-9)  # still pointing down
    finally:
        world.close()


def test_a_force_on_the_tip_is_read_by_the_tip_sensor_and_balanced_by_hand_and_grip() -> None:
    """Statics of the held tool under a 2 mN lateral tissue force on the tip: the sensor reads its
    reaction (the tip's push on the tissue), the hand's spring takes the force at the grip
    (displacement F / k), the grip's rotational spring the moment of the force about the grip
    (tilt |r x F| / K, r the 70 mm from the grip to the tip)."""
    push = (0.002, 0.0, 0.0)
    grip = GripParams()
    world, tool, side, start = _held(grip, tissue=ConstantForce(push), seconds=3.0)
    try:
        assert side.tip_wrench[:3] == pytest.approx((-0.002, 0.0, 0.0), abs=1e-8)
        assert side.tissue_force == pytest.approx((-0.002, 0.0, 0.0), abs=1e-15)
        shift = np.array(tool.grip_xyz()) - start
        assert shift[0] == pytest.approx(0.002 / STILL.stiffness, rel=1e-3)
        arm = DEFAULT_TOOL.handle_length / 2 + DEFAULT_TOOL.shaft_length
        tilt = np.linalg.norm(rotation_error(tool.grip_quaternion(), (1.0, 0.0, 0.0, 0.0)))
        assert tilt == pytest.approx(0.002 * arm / grip.rotational_stiffness, rel=1e-2)
    finally:
        world.close()


def test_the_grip_restores_a_tilt_at_its_natural_frequency() -> None:
    """A tool tilted 0.05 rad in a still hand swings back: the tilt decays (the grip's damping)
    with the damped period 2 pi / (w sqrt(1 - zeta^2)), w = sqrt(K / I), I about the grip."""
    grip = GripParams()
    world = World()
    tool = FreehandTool(world, DEFAULT_TOOL, grip)
    try:
        tilt0 = 0.05
        held = np.array((1.0, 0.0, 0.0, 0.0))  # pointing down; tilted 0.05 rad about world y
        start = (Rotation.from_rotvec((0.0, tilt0, 0.0)) * Rotation.from_quat(held)).as_quat()
        world.client.resetBasePositionAndOrientation(tool.body, tool.grip_xyz(), start.tolist())
        exact = SensorParams.isotropic(noise=0.0)
        side = SlaveSide(world, tool, None, SensorModel(exact, 0, 0.001), SensorModel(exact, 1, 0.001))
        operator = ScriptedOperator([Segment("hold", duration=1e3)], np.array(tool.grip_xyz()), STILL, 0)
        angles = []
        for _ in range(1500):
            side.step(operator.step(tool.grip_xyz(), tool.grip_velocity()))
            angles.append(rotation_error(tool.grip_quaternion(), tuple(held))[1])
        angles = np.array(angles)
        inertia = grip_inertia(DEFAULT_TOOL)[0]
        omega = math.sqrt(grip.rotational_stiffness / inertia)
        zeta = grip.rotational_damping / (2 * math.sqrt(grip.rotational_stiffness * inertia))
        period = 2 * math.pi / (omega * math.sqrt(1 - zeta**2))
        downward = np.flatnonzero((angles[:-1] > 0) & (angles[1:] <= 0)) * 0.001
        assert np.diff(downward).mean() == pytest.approx(period, rel=0.03)
        assert np.abs(angles).max() <= tilt0 * (1 + 1e-9)  # no swing beyond the start
        assert np.abs(angles[-100:]).max() < 0.01 * tilt0
    finally:
        world.close()


unit_quaternions = st.tuples(*(st.floats(-1.0, 1.0) for _ in range(4))).filter(
    lambda q: math.sqrt(sum(v * v for v in q)) > 0.1
)


@given(unit_quaternions, unit_quaternions)
def test_the_float_rotation_error_is_scipys_rotation_vector(q, r) -> None:
    q = tuple(np.array(q) / np.linalg.norm(q))
    r = tuple(np.array(r) / np.linalg.norm(r))
    fast = np.array(rotation_error(q, r))
    reference = rotation_error_reference(q, r)
    if np.linalg.norm(reference) > math.pi - 1e-6:  # at pi both ways round are the shorter
        return
    assert np.allclose(fast, reference, atol=1e-9)


def test_the_sampled_margin_is_the_factor_to_jurys_bound() -> None:
    """a = K T^2 / I, b = B T / I; stable iff b < 2 and a + 2 b < 4: the margin scales both onto
    the bound. 200 N/m, 5 N s/m on 51.1 g at 1 ms: a = 0.003914, b = 0.09785, 4 / 0.1996."""
    a, b = 200 * 1e-6 / 0.0511, 5 * 1e-3 / 0.0511
    margin = sampled_margin(200.0, 5.0, 0.0511, 0.001)
    assert margin == pytest.approx(4 / (a + 2 * b), rel=1e-12)
    assert margin * a + 2 * margin * b == pytest.approx(4.0)
    assert sampled_margin(0.0, 0.1, 0.001, 0.01) == pytest.approx(2.0)  # b = 1: the b < 2 bound
    assert sampled_margin(0.0, 0.0, 1.0, 0.001) == math.inf


def test_the_shipped_freehand_session_traces_the_wire_without_a_robot(tmp_path: Path) -> None:
    config = load_session("configs/sessions/freehand_path_tracing.yaml")
    assert config.mode == "freehand" and config.controller is None and config.scaling is None
    trace = tmp_path / "freehand.rrd"
    summary = run_session(config, trace, duration=2.0)
    assert summary["mode"] == "freehand"
    assert summary["controller_cycles"] is None and summary["controller_failures"] is None
    assert summary["safety_violations"] == []
    channels = read_trace(trace)
    assert not any(name.startswith(("controller/", "tool/", "scaling/limit")) for name in channels)
    assert np.isnan(channels["tip/force_filtered"][1]).all()  # nothing filters the tip reading
    ticks, distance = channels["task/path_distance"]
    assert len(ticks) == 2000
    # The hand traces the task path (the wire 3 mm out) as it sees it: with its drift (0.5 mm
    # SD) and tremor the tip strays from it, but stays nearer to it than the wire itself is.
    assert np.nanmax(distance) < 3e-3
    _, position = channels["tip/position"]
    assert position[-1, 0] > position[0, 0] + 0.003  # moving along the wire (+x)
    entities = {chunk.entity_path for chunk in RrdReader(trace).stream()}
    assert {"/world/tool", "/world/tip/trail", "/world/phantom/wire"} <= entities
    assert not any(entity.endswith("/joints") or "/constraints" in entity for entity in entities)


# -- refusals ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "key", "expected"),
    [
        ({"scaling": {"mode": "cooperative"}}, "scaling", "no robot scales the hand's force"),
        ({"controller": {}}, "controller", "no robot, no controller"),
        ({"master": {"device": "Touch"}}, "master", "teleoperation's"),
        ({"mapping": None}, "mapping", "teleoperation's"),
        ({"fixtures": {"file": "x.yaml"}}, "fixtures", "teleoperation's"),
        ({"sim.robot": {"kind": "arm"}}, "sim.robot.kind", "the hand holds the tool"),
        ({"sim.robot": {"max_tip_speed": 0.01}}, "sim.robot.max_tip_speed", "the hand holds the tool"),
        ({"sim.registration": {"fiducial_error": 0.0003}}, "sim.registration", "no controller"),
        (
            {"faults": [{"kind": "handle_sensor_dead", "start": 0.1, "end": 0.2}]},
            "faults[0].kind",
            "freehand",
        ),
        ({"faults": [{"kind": "slave_stall", "start": 0.1, "end": 0.2}]}, "faults[0].kind", "freehand"),
        (
            {"sim.phantom": None, "operator.script": [{"hold": 1.0}]},
            "freehand.wire_offset",
            "no skull phantom",
        ),
        (
            {"sim.tissue": {"kind": "slab", "point": [0.0, 0.0, 0.139], "normal": [0, 0, 1]}},
            "sim.tissues",
            "no tissue in freehand mode",
        ),
        ({"sim.phantom": None}, "operator.script[1].trace_path", "the wire is the skull phantom's"),
        ({"freehand.wire_offset": -0.001}, "freehand.wire_offset", ">= 0"),
        ({"freehand.grip": {"weight_support": 1.5}}, "freehand.grip.weight_support", "<= 1"),
        ({"operator.hand.damping": 60.0}, "operator.hand.damping", "a gain margin of 2"),
        ({"freehand.grip": {"rotational_damping": 0.001}}, "freehand.grip.rotational_damping", "gain margin"),
    ],
)
def test_a_freehand_file_with_what_makes_no_sense_without_a_robot_is_refused(
    tmp_path: Path, changes: dict, key: str, expected: str
) -> None:
    path = session_variant(tmp_path, "freehand_path_tracing", changes)
    with pytest.raises(ConfigError) as error:
        load_session(path)
    assert error.value.key == key
    assert str(path) in str(error.value) and expected in str(error.value)


def test_the_admissions_margins_are_the_hand_computed_ones(tmp_path: Path) -> None:
    """operator.hand.damping 60 N s/m on the 51.1 g tool at 1 ms: b = 1.174, margin 1.70 < 2
    (refused above); 50 N s/m: b = 0.978, a = 0.0029 (150 N/m), margin 2.04: admitted."""
    assert sampled_margin(150.0, 60.0, tool_mass(DEFAULT_TOOL), 0.001) < 2.0
    assert sampled_margin(150.0, 50.0, tool_mass(DEFAULT_TOOL), 0.001) > 2.0
    load_session(session_variant(tmp_path, "freehand_path_tracing", {"operator.hand.damping": 50.0}))


def test_a_robot_mode_file_with_a_freehand_section_is_refused(tmp_path: Path) -> None:
    path = session_variant(tmp_path, "skull_path_tracing", {"freehand": {"wire_offset": 0.003}})
    with pytest.raises(ConfigError) as error:
        load_session(path)
    assert error.value.key == "freehand" and "freehand mode's" in str(error.value)
