"""The force-controlled protocol and the tissue characterization (issue 16, part 2; seed slide
95; docs/study_tissue_characterization.md): the protocol's levels and segments, the refusals at
load, the plan's early end (travel, tear) and the hand's wrench in a level, the curve's dwells,
the region rule on synthetic curves with known breakpoints, a session at the limit check's
boundary, and one small study (levels 1-7 mN, 3 s dwells) whose trace shows the force held
within the sensor's noise, the observed strain equal to the tension law's, and the regions
where the law puts them."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.config import ConfigError, Reader, read_yaml
from sims.force_protocol import levels
from sims.hand import HandParams
from sims.membrane_law import MembraneParams
from sims.operator import ScriptedOperator
from sims.plan import Plan
from sims.script import Segment, read_script
from teleop.session.config import load_session_document
from teleop.session.runner import run_session
from teleop.study.config import load_study
from teleop.study.metrics_tissue import curve
from teleop.study.runner import run_study
from teleop.study.tissue_curve import SETTLED_DRIFT, Dwell, regions
from teleop.trace import read_trace

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "sessions" / "tissue_force_protocol.yaml"
PULL = np.array([-1.0, 0.0, 1.0]) / math.sqrt(2.0)
DWELL_S = 3.0  # the small study's dwell: its second half (1.5 s) is measured
L0 = 0.002  # m: the shipped session's flap (front 2 mm from the grasp)


# --- the protocol as written ---------------------------------------------------------------------


def test_levels_run_from_start_to_stop_in_whole_steps() -> None:
    assert levels(0.001, 0.001, 0.010) == pytest.approx([0.001 * i for i in range(1, 11)], abs=1e-15)
    assert levels(0.005, -0.002, 0.001) == pytest.approx([0.005, 0.003, 0.001], abs=1e-15)
    assert levels(0.002, 0.001, 0.002) == (0.002,)
    assert levels(0.001, 0.001, 0.0045) is None  # not a whole number of steps
    assert levels(0.003, 0.001, 0.001) is None  # the step leads away from stop


def test_a_protocol_places_one_force_segment_per_level() -> None:
    entry = {"force_steps": [0, 0, 2], "start": 0.001, "step": 0.001, "stop": 0.003, "dwell": 4.0}
    script = read_script(Reader("s.yaml"), [{"hold": 0.5}, entry, {"release": 1.0}])
    assert script.segment_kinds == ("hold", "force_steps", "force_steps", "force_steps", "release")
    segments = script.place(np.zeros(3))
    forces = np.array([s.force for s in segments if s.kind == "force"])
    np.testing.assert_allclose(forces, [[0, 0, 0.001], [0, 0, 0.002], [0, 0, 0.003]], rtol=0, atol=1e-15)
    assert all(s.duration == 4.0 and s.distance == 0.005 for s in segments if s.kind == "force")


PROTOCOL = {"force_steps": [-1, 0, 1], "start": 0.001, "step": 0.001, "stop": 0.010}


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"stop": 0.0105}, "operator.script[0].stop"),
        ({"step": 0.0}, "operator.script[0].step"),
        ({"step": -0.001, "start": 0.010, "stop": 0.001}, "operator.script[0].step"),  # descending
        ({"step": 1e-320}, "operator.script[0].step"),  # (stop - start) / step overflowed
        ({"step": 9e-7}, "operator.script[0].step"),  # below the 1 uN minimum
        ({"start": -0.001}, "operator.script[0].start"),
        ({"dwell": 0.0}, "operator.script[0].dwell"),
        ({"travel": 0.031}, "operator.script[0].travel"),  # over the 3 cm cap
    ],
)
def test_a_bad_protocol_is_refused_at_its_key(change: dict, key: str) -> None:
    with pytest.raises(ConfigError) as error:
        read_script(Reader("s.yaml"), [{**PROTOCOL, **change}, {"release": 1.0}])
    assert error.value.key == key


def test_the_largest_travel_and_the_smallest_step_are_read() -> None:
    entry = {**PROTOCOL, "travel": 0.03, "step": 1e-6, "start": 0.001, "stop": 0.001 + 999e-6}
    (step, _) = read_script(Reader("s.yaml"), [entry, {"release": 1.0}]).steps
    assert step.travel == 0.03 and len(step.levels) == 1000


@pytest.mark.parametrize(
    ("script", "key", "words"),
    [
        ([PROTOCOL], "operator.script[0].force_steps", "a finished plan holds no force"),
        ([{"hold": 1.0}, PROTOCOL], "operator.script[1].force_steps", "a finished plan holds no force"),
        ([PROTOCOL, PROTOCOL, {"release": 1.0}], "operator.script[1].force_steps", "one force_steps"),
        ([PROTOCOL, {"move_by": [0, 0, 0.001]}], "operator.script[1].move_by", "relative"),
        (
            [PROTOCOL, {"hold": 1.0}, {"peel": [0, 0, 1], "distance": 0.001}],
            "operator.script[2].peel",
            "relative",
        ),
        ([PROTOCOL, {"trace_path": [[0, 0, 0.1]]}], "operator.script[1].trace_path", "relative"),
        ([PROTOCOL, {"approach": [0, 0, 0.1]}], "operator.script[1].approach", "relative"),
    ],
)
def test_a_script_the_protocol_cannot_end_or_be_followed_by_is_refused(script, key: str, words: str) -> None:
    """The protocol is not last (the plan would end in a level and the hand hold its force on),
    is the only one, and no step after it is placed from where the hand was before it."""
    with pytest.raises(ConfigError) as error:
        read_script(Reader("s.yaml"), script)
    assert error.value.key == key and words in error.value.expected


def test_absolute_steps_after_the_protocol_are_read() -> None:
    after = [{"hold": 0.5}, {"move_to": [0, 0, 0.1]}, {"follow": [[0, 0, 0.1]]}, {"release": 1.0}]
    script = read_script(Reader("s.yaml"), [PROTOCOL, *after])
    assert [s.kind for s in script.steps] == ["force_steps", "hold", "move_to", "follow", "release"]


# --- the plan and the hand during a protocol ------------------------------------------------------


LEVELS = [
    Segment(
        "force",
        duration=0.01,
        force=np.array([0.0, 0.0, f]),
        direction=np.array([0.0, 0.0, 1.0]),
        distance=0.005,
    )
    for f in (0.001, 0.002, 0.003)
]


def _plan() -> Plan:
    return Plan([*LEVELS, Segment("hold", duration=1.0)], np.zeros(3), HandParams(), 0.001)


def test_the_protocol_ends_past_its_travel_and_skips_its_levels() -> None:
    """Seen tip 4.9 mm from the protocol's start: the level runs on; 5.1 mm (past the 5 mm
    travel): the level ends and the next step is the hold, the other levels skipped."""
    plan = _plan()
    plan.advance(1.0, (0.0, 0.0, 0.0))
    plan.advance(1.0, (0.0, 0.0, 0.0049))
    assert (plan.index, plan.kind) == (0, "force")
    plan.advance(1.0, (0.0, 0.0, 0.0051))
    assert (plan.index, plan.kind) == (3, "hold")
    assert plan.position == (0.0, 0.0, 0.0051)  # the hold starts where the tool is


def test_the_protocol_ends_on_a_tear() -> None:
    plan = _plan()
    plan.failures = 2.0  # the tears before the protocol
    plan.advance(1.0, (0.0, 0.0, 0.0))
    plan.advance(1.0, (0.0, 0.0, 0.0))
    assert (plan.index, plan.kind) == (0, "force")
    plan.failures = 3.0
    plan.advance(1.0, (0.0, 0.0, 0.0))
    assert (plan.index, plan.kind) == (3, "hold")


def test_a_level_runs_its_dwell_then_the_next() -> None:
    plan = _plan()
    indices = []
    for _ in range(31):
        plan.advance(1.0, (0.0, 0.0, 0.0))
        indices.append(plan.index)
    assert indices == [0] * 10 + [1] * 10 + [2] * 10 + [3]


def test_the_hand_holds_exactly_gamma_f_d_in_a_level_and_nothing_once_the_plan_ended() -> None:
    """During a level the wrench is gamma x F d whatever the handle's place and speed (with
    tremor and drift on: a held force, not a spring); a plan ended in a level holds none."""
    tears = [0.0]
    hand = ScriptedOperator(
        LEVELS[:2], np.zeros(3), HandParams(), 7, 0.001, force_gain=250.0, failures=lambda: tears[0]
    )
    for k in range(20):
        wrench = hand.step((0.001 * k, -0.002, 0.003), (0.01, 0.0, -0.02))
        level = 0.001 if k < 10 else 0.002
        assert wrench == (0.0, 0.0, 250.0 * level, 0.0, 0.0, 0.0)
    assert hand.step((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)) == (0.0,) * 6 and hand.finished
    hand = ScriptedOperator(
        LEVELS[:2], np.zeros(3), HandParams(), 7, 0.001, force_gain=250.0, failures=lambda: tears[0]
    )
    hand.step((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    tears[0] = 1.0  # the flap tore: the protocol (and here the plan) ends
    assert hand.step((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)) == (0.0,) * 6 and hand.finished


def _document() -> dict:
    return copy.deepcopy(read_yaml(BASE))


@pytest.mark.parametrize(
    ("changes", "key", "words"),
    [
        ({("scaling", "limit", "f_max"): 0.007}, "scaling.limit.f_max", "cut short by the limit"),
        # just below the boundary: 1.1 x 16.1 mN - 4 sigma_e - 4 sqrt(2) sigma_e = 9.92 mN < 10 mN
        ({("scaling", "limit", "f_max"): 0.0161}, "scaling.limit.f_max", "cut short by the limit"),
        # gamma 250 x 10 mN x 1.1 = 2.75 N over a 2.7 N handle sensor
        ({("sim", "handle_sensor", "range"): 2.7}, "operator.script[0].stop", "handle sensor"),
        # 10 mN x 1.1 + 4 x 2 mN (the axial SD) = 19 mN: over a 18.9 mN range, under 20 mN
        (
            {("sim", "tip_sensor", "axial", "range"): 0.0189, ("scaling", "limit"): None},
            "operator.script[0].stop",
            "reading SDs",
        ),
        (
            {("scaling", "local_minimization"): {"gamma_lateral": 5000.0, "sensitivity": 0.5}},
            "scaling.local_minimization",
            "lateral gain",
        ),
        ({("scaling", "admittance", "gamma"): 400.0}, "operator.script[0].stop", "force_ceiling"),
        (
            {
                ("operator", "script", 0, "stop"): 0.019,
                ("scaling", "limit"): None,
                ("scaling", "admittance", "gamma"): 100.0,
            },
            "operator.script[0].stop",
            "tip sensor",
        ),
    ],
)
def test_a_session_that_cannot_hold_the_protocol_is_refused(changes: dict, key: str, words: str) -> None:
    """A limit that would cut the top level (7 mN, and 16.1 mN just below the boundary), a
    handle force gamma x 10 mN over the hand's 3 N ceiling or the handle sensor's range, a level
    the tip sensor cannot read with the safety margin and 4 reading SDs, a lateral gain that
    moves the admittance's rest: each refused at load, naming its key."""
    document = _document()
    for path, value in changes.items():
        where = document
        for part in path[:-1]:
            where = where[part]
        where[path[-1]] = value
    with pytest.raises(ConfigError) as error:
        load_session_document(document, BASE)
    assert error.value.key == key and words in error.value.expected


def test_the_protocol_needs_the_cooperative_mode() -> None:
    document = _document()
    document["session"]["mode"] = "freehand"
    for section in ("scaling", "controller"):
        del document[section]
    del document["sim"]["robot"]
    document["freehand"] = {}
    with pytest.raises(ConfigError) as error:
        load_session_document(document, BASE)
    assert error.value.key == "operator.script[0].force_steps" and "cooperative" in error.value.expected


# --- the region rule -------------------------------------------------------------------------------


def _synthetic(toe: int, linear: int, failure: int, stiffness: float, softening: bool) -> list[Dwell]:
    """Dwells at 1 mN steps: `toe` on an exponential toe (its increments' stiffness rising to at
    most half the linear one), `linear` on a line of `stiffness` (N per unit strain) from the
    toe's end, then `failure` dwells: softening (halving at every step) and settled
    (`softening`), or unsettled."""
    dwells, strain = [], 0.0
    for i in range(toe + linear + failure):
        force = 0.001 * (i + 1)
        if i < toe:
            k = stiffness * 0.5 * math.exp(-1.5 * (toe - 1 - i))
        elif i < toe + linear:
            k = stiffness
        else:
            k = stiffness * 0.5 ** (i - toe - linear + 1)
        strain += 0.001 / k
        settled = i < toe + linear or softening
        dwells.append(Dwell(force, force, strain, 0.0 if settled else 10 * SETTLED_DRIFT, settled))
    return dwells


@settings(max_examples=60, deadline=None)
@given(
    toe=st.integers(1, 4),
    linear=st.integers(2, 8),
    failure=st.integers(0, 3),
    stiffness=st.floats(0.005, 0.5),
    softening=st.booleans(),
)
def test_the_rule_finds_known_breakpoints(toe, linear, failure, stiffness, softening) -> None:
    """The linear run starts at the toe's last point (the first increment at the line's
    stiffness ends there) and ends at the last linear dwell; its slope is the line's."""
    dwells = _synthetic(toe, linear, failure, stiffness, softening)
    found = regions(dwells)
    assert found.first == toe and found.last == toe + linear
    assert found.stiffness == pytest.approx(stiffness, rel=1e-9)
    assert found.labels == ("toe",) * (toe - 1) + ("linear",) * (linear + 1) + ("failure",) * failure
    force, strain = found.breakpoint("toe_linear", dwells)
    assert force == dwells[toe - 1].force and strain == dwells[toe - 1].strain


@settings(max_examples=30, deadline=None)
@given(
    toe=st.integers(1, 4),
    linear=st.integers(2, 8),
    failure=st.integers(1, 3),
    stiffness=st.floats(0.005, 0.5),
    softening=st.booleans(),
)
def test_the_linear_failure_breakpoint_is_the_last_linear_dwell(
    toe, linear, failure, stiffness, softening
) -> None:
    dwells = _synthetic(toe, linear, failure, stiffness, softening)
    force, strain = regions(dwells).breakpoint("linear_failure", dwells)
    assert force == dwells[toe + linear - 1].force and strain == dwells[toe + linear - 1].strain


@settings(max_examples=20, deadline=None)
@given(toe=st.integers(1, 4), linear=st.integers(2, 8), stiffness=st.floats(0.005, 0.5))
def test_without_failure_there_is_no_linear_failure_breakpoint(toe, linear, stiffness) -> None:
    dwells = _synthetic(toe, linear, 0, stiffness, True)
    assert all(math.isnan(x) for x in regions(dwells).breakpoint("linear_failure", dwells))


def _from_increments(stiffness: list[float]) -> list[Dwell]:
    """Settled dwells at 1 mN steps whose increments have the given stiffness (N per unit strain)."""
    strain = np.cumsum([0.001 / k for k in stiffness])
    return [Dwell(0.001 * (i + 1), 0.001 * (i + 1), float(e), 0.0, True) for i, e in enumerate(strain)]


def test_a_long_flat_toe_does_not_take_the_linear_region() -> None:
    """Five toe increments at half the line's stiffness (a run within 15 %, longer than the
    line's two) and one softening: the linear region is the stiffest run, points 5-7."""
    dwells = _from_increments([0.5, 0.51, 0.5, 0.49, 0.5, 1.0, 1.0, 0.5])
    found = regions(dwells)
    assert (found.first, found.last) == (5, 7)
    assert found.stiffness == pytest.approx(1.0, rel=1e-9)
    assert found.labels == ("toe",) * 4 + ("linear",) * 3 + ("failure",)


@pytest.mark.parametrize("seed", range(6))
def test_the_rule_finds_the_breakpoints_under_noise_with_the_shipped_toe_gap(seed: int) -> None:
    """A toe whose last increment is 27 % below the line (the shipped law's gap: at 2 mN its
    stiffness is 0.73 E L0), the line's increments with 3 % noise, then two softening: the
    regions are the law's, the stiffness within the noise of the line's."""
    rng = np.random.default_rng(seed)
    toe = [0.73 * math.exp(-1.0 * (2 - j)) for j in range(3)]
    line = (1.0 + 0.03 * rng.standard_normal(6)).tolist()
    dwells = _from_increments([*toe, *line, 0.5, 0.25])
    found = regions(dwells)
    assert (found.first, found.last) == (3, 9)
    assert found.stiffness == pytest.approx(1.0, rel=0.05)


def test_a_curve_linear_from_the_origin_has_no_toe_and_one_without_a_line_no_region() -> None:
    line = [Dwell(0.001 * i, 0.001 * i, 0.02 * i, 0.0, True) for i in range(1, 5)]
    found = regions(line)
    assert found.first == 0 and math.isnan(found.breakpoint("toe_linear", line)[0])
    assert found.stiffness == pytest.approx(0.05, rel=1e-12)
    # the stiffness doubling at every step is never within the 15 % tolerance: no linear region
    rising = [Dwell(0.001 * i, 0.001 * i, 1.0 - 0.5**i, 0.0, True) for i in range(1, 6)]
    found = regions(rising)
    assert found.first is None and math.isnan(found.stiffness) and set(found.labels) == {"toe"}


# --- the curve's dwells ----------------------------------------------------------------------------


def _config(direction=(-1, 0, 1)):
    document = _document()
    document["operator"]["script"][0].update({"force_steps": list(direction), "stop": 0.003, "dwell": 0.01})
    return load_session_document(document, BASE)


def _channels(segments: list[int]) -> dict:
    """A trace of the protocol's levels (segment per tick), the tip moving 0.02 mm a tick along
    the pull (-1, 0, 1) / sqrt(2) from the grasp, the sensed force the level's; no tissue/peel
    channel (no membrane channel: no tears)."""
    ticks = np.arange(len(segments))
    position = np.array([0.0, 0.0, 0.14]) + 2e-5 * ticks[:, None] * PULL
    force = np.array([0.001 * (s + 1) if s < 3 else 0.0 for s in segments])[:, None] * PULL
    return {
        "operator/segment": (ticks, np.asarray(segments, dtype=float)),
        "tip/position": (ticks, position),
        "tip/force_sensed": (ticks, force),
    }


def test_a_dwell_the_session_end_cut_is_left_out_one_the_protocol_ended_is_kept() -> None:
    config = _config()
    cut = curve(_channels([0] * 10 + [1] * 10 + [2] * 6), config, 0.001)  # the trace ends in level 3
    assert [d.level for d in cut] == [0.001, 0.002]
    ended = curve(_channels([0] * 10 + [1] * 10 + [2] * 6 + [3] * 4), config, 0.001)  # travel ended it
    assert [d.level for d in ended] == [0.001, 0.002, 0.003] and not ended[2].settled
    # the strain of the first dwell's second half: ticks 5-9 moved 0.02 mm each along the pull
    # (L0 is 2 mm to the front coordinates 6 digits: 1.9999975 mm)
    assert ended[0].strain == pytest.approx(np.mean(2e-5 * np.arange(5, 10)) / L0, rel=1e-5)


def test_the_strain_is_nan_when_the_pull_is_not_along_the_flap() -> None:
    """The flap runs from its front to the grasp along (-1, 0, 1) / sqrt(2); a pull along z
    (d . e = 0.71 < 0.99) strains it otherwise than along d: no strain, no regions."""
    dwells = curve(_channels([0] * 10 + [1] * 10 + [2] * 10 + [3] * 4), _config((0, 0, 1)), 0.001)
    assert len(dwells) == 3 and all(math.isnan(d.strain) for d in dwells)
    assert math.isnan(regions(dwells).stiffness)


# --- the limit check's boundary ------------------------------------------------------------------


def test_a_top_level_the_limit_check_admits_is_held(tmp_path: Path) -> None:
    """f_max 16.2 mN admits a 10 mN top level (1.1 f_max - 4 sigma_e - 4 sqrt(2) sigma_e =
    10.02 mN with sigma_e 0.81 mN; 16.1 mN is refused above): the level's dwell, from a flap
    that neither peels (8 mN adhesion) nor tears (30 mN), holds its mean within the tip
    sensor's smallest SD (0.25 mN) of 10 mN, and the limit never slows a loaded axis there."""
    document = _document()
    document["session"]["duration"] = 2.0
    document["scaling"]["limit"]["f_max"] = 0.0162
    document["sim"]["tissue"].update(
        {"adhesion_hard": 0.008, "adhesion_soft": 0.008, "tensile_strength": 0.03}
    )
    document["operator"]["script"] = [
        {"force_steps": [-1, 0, 1], "start": 0.010, "step": 0.001, "stop": 0.010, "dwell": 1.5},
        {"release": 0.5},
    ]
    run_session(load_session_document(document, BASE), tmp_path / "edge.rrd")
    channels = read_trace(tmp_path / "edge.rrd")
    ticks, segment = channels["operator/segment"]
    held = np.flatnonzero(np.asarray(segment).ravel() == 0)[750:]  # the dwell's second half
    exact = np.asarray(channels["tip/force_exact"][1]).reshape(len(ticks), 3)[held] @ PULL
    assert len(held) == 750
    assert abs(exact.mean() - 0.010) < 0.00025
    factors = np.asarray(channels["scaling/limit_factors"][1]).reshape(len(ticks), 3)[held]
    assert np.all(factors[:, [0, 2]] == 1.0)  # x and z carry the pull


# --- one small study ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_study(tmp_path_factory) -> tuple[dict, Path]:
    """The shipped session's protocol at 2-7 mN, 3 s dwells, one trial: its row and kept trace.
    It starts at the toe's end (2 mN): a 1 mN first level from the slack flap settles in about
    2 s (docs/study_tissue_characterization.md), and a 3 s dwell's second half would drift."""
    folder = tmp_path_factory.mktemp("tissue")
    path = folder / "small.yaml"
    path.write_text(
        f"study: {{name: small, base: {BASE}, duration: {6 * DWELL_S + 0.2}, trials: 1}}\n"
        "factors:\n  level:\n"
        f"    nominal: {{set: {{operator.script.0.start: 0.002, operator.script.0.stop: 0.007,"
        f" operator.script.0.dwell: {DWELL_S}}}}}\n"
        "metrics: [toe_linear_force_n, toe_linear_strain, linear_failure_force_n, linear_stiffness_n, tears]\n"
        "plots:\n  - {kind: tissue_curve, metric: linear_stiffness_n, x: level}\n"
    )
    result = run_study(load_study(path), folder / "out", workers=1, progress=False)
    (row,) = result.rows
    assert row["status"] == "ok", row["message"]
    return row, folder / "out"


def test_the_protocol_holds_its_force_within_the_sensor_noise(small_study) -> None:
    """Over each dwell's measured part (its second half, after 1.5 s), the exact tip force
    along the pull stays within 0.5 mN of the level at every tick (4 x the largest SD measured
    over a dwell, 0.115 mN: a force of 0 at the 2 mN level fails it), its SD is below the
    sensor's smallest (0.25 mN, transverse) and its mean within 0.1 mN of the level. Measured:
    SD 0.05-0.115 mN, largest deviation 0.19-0.31 mN, mean within 0.05 mN."""
    row, _ = small_study
    channels = read_trace(row["trace"])
    ticks, segment = channels["operator/segment"]
    exact = np.asarray(channels["tip/force_exact"][1]).reshape(len(ticks), 3) @ PULL
    for index, level in enumerate((0.002, 0.003, 0.004, 0.005, 0.006)):  # below the 6.9 mN peel
        dwell = exact[np.flatnonzero(np.asarray(segment).ravel() == index)]
        assert len(dwell) == round(DWELL_S / 1e-3)
        held = dwell[len(dwell) // 2 :]
        assert np.max(np.abs(held - level)) < 0.0005
        assert held.std() < 0.00025
        assert abs(held.mean() - level) < 0.0001


def test_the_curve_follows_the_tension_law_and_its_regions(small_study) -> None:
    """Below the peel the observed strain is the flap's: the law's strain at the held force
    (sims/membrane_law.py, at L0 = 2 mm); the toe ends at the law's 2 mN, the linear region's
    stiffness is its E L0, the front peels at 7 mN (Kendall's 6.9 mN at 45 degrees)."""
    row, out = small_study
    law = MembraneParams().strain_law(L0)
    assert row["toe_linear_force_n"] == pytest.approx(0.002, abs=1e-4)
    assert row["toe_linear_strain"] == pytest.approx(law.strain_for(row["toe_linear_force_n"]), abs=0.01)
    assert row["linear_stiffness_n"] == pytest.approx(law.modulus, rel=0.05)
    assert row["linear_failure_force_n"] == pytest.approx(0.006, abs=1e-4)
    assert row["tears"] == 0
    assert (out / "plot1_tissue_curve_linear_stiffness_n.png").stat().st_size > 10_000
