"""The force-controlled protocol and the tissue characterization (issue 16, part 2; seed slide
95; docs/study_tissue_characterization.md): the protocol's levels and segments, the refusals at
load, the region rule on synthetic curves with known breakpoints, and one small study (levels
1-8 mN, 4 s dwells) whose trace shows the force held within the sensor's noise, the observed
strain equal to the tension law's, and the regions where the law puts them."""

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
from sims.membrane_law import MembraneParams
from sims.script import read_script
from teleop.session.config import load_session_document
from teleop.study.config import load_study
from teleop.study.runner import run_study
from teleop.study.tissue_curve import LINEAR_TOLERANCE, SETTLED_DRIFT, Dwell, regions
from teleop.trace import read_trace

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "sessions" / "tissue_force_protocol.yaml"
PULL = np.array([-1.0, 0.0, 1.0]) / math.sqrt(2.0)
DWELL_S = 4.0  # the small study's dwell: its second half (2 s) is measured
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


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"stop": 0.0105}, "operator.script[0].stop"),
        ({"step": 0.0}, "operator.script[0].step"),
        ({"start": -0.001}, "operator.script[0].start"),
        ({"dwell": 0.0}, "operator.script[0].dwell"),
    ],
)
def test_a_bad_protocol_is_refused_at_its_key(change: dict, key: str) -> None:
    entry = {"force_steps": [-1, 0, 1], "start": 0.001, "step": 0.001, "stop": 0.010, **change}
    with pytest.raises(ConfigError) as error:
        read_script(Reader("s.yaml"), [entry])
    assert error.value.key == key


def _document() -> dict:
    return copy.deepcopy(read_yaml(BASE))


@pytest.mark.parametrize(
    ("changes", "key", "words"),
    [
        ({("scaling", "limit", "f_max"): 0.007}, "scaling.limit.f_max", "cut the protocol short"),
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
    """A limit below the top level (the shipped peel's 7 mN holds the estimate to 4.47 mN), a handle force
    gamma x 10 mN over the hand's 3 N ceiling, a level the 20 mN sensor cannot read with the
    safety margin: each refused at load, naming its key."""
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
    force, _ = found.breakpoint("linear_failure", dwells)
    assert (force == dwells[toe + linear - 1].force) if failure else math.isnan(force)


def test_a_curve_linear_from_the_origin_has_no_toe_and_one_without_a_line_no_region() -> None:
    line = [Dwell(0.001 * i, 0.001 * i, 0.02 * i, 0.0, True) for i in range(1, 5)]
    found = regions(line)
    assert found.first == 0 and math.isnan(found.breakpoint("toe_linear", line)[0])
    assert found.stiffness == pytest.approx(0.05, rel=1e-12)
    # the stiffness doubling at every step is never within the tolerance: no linear region
    rising = [Dwell(0.001 * i, 0.001 * i, 1.0 - 0.5**i, 0.0, True) for i in range(1, 6)]
    assert 1 + LINEAR_TOLERANCE < 2.0
    found = regions(rising)
    assert found.first is None and math.isnan(found.stiffness) and set(found.labels) == {"toe"}


# --- one small study ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_study(tmp_path_factory) -> tuple[dict, Path]:
    """The shipped session's protocol at 1-8 mN, 4 s dwells, one trial: its row and kept trace."""
    folder = tmp_path_factory.mktemp("tissue")
    path = folder / "small.yaml"
    path.write_text(
        f"study: {{name: small, base: {BASE}, duration: {8 * DWELL_S}, trials: 1}}\n"
        "factors:\n  level:\n"
        f"    nominal: {{set: {{operator.script.0.stop: 0.008, operator.script.0.dwell: {DWELL_S}}}}}\n"
        "metrics: [toe_linear_force_n, toe_linear_strain, linear_failure_force_n, linear_stiffness_n, tears]\n"
        "plots:\n  - {kind: tissue_curve, metric: linear_stiffness_n, x: level}\n"
    )
    result = run_study(load_study(path), folder / "out", workers=1, progress=False)
    (row,) = result.rows
    assert row["status"] == "ok", row["message"]
    return row, folder / "out"


def test_the_protocol_holds_its_force_within_the_sensor_noise(small_study) -> None:
    """Over each dwell's measured part (after its 2 s settling time), the exact tip force along
    the pull stays within the tip sensor's SD along it at every tick, its SD is below the
    sensor's smallest (0.25 mN, transverse) and its mean within 0.1 mN of the level. The first
    level, from the slack flap, is the slowest: the toe's stiffness is near 0 at no strain, so
    the loop's time constant 1 / (alpha gamma k) is 0.5 s at 0.5 mN (it is within 0.1 mN after
    about 2 s; the later levels after 0.25 s: docs/study_tissue_characterization.md)."""
    row, _ = small_study
    channels = read_trace(row["trace"])
    ticks, segment = channels["operator/segment"]
    exact = np.asarray(channels["tip/force_exact"][1]).reshape(len(ticks), 3) @ PULL
    sigma = math.sqrt(0.5 * 0.00025**2 + 0.5 * 0.002**2)  # transverse x, axial z (the vertical shaft)
    for level in range(1, 7):  # 1-6 mN: below the front's peel threshold (6.9 mN)
        dwell = exact[np.flatnonzero(np.asarray(segment).ravel() == level - 1)]
        assert len(dwell) == round(DWELL_S / 1e-3)
        held = dwell[len(dwell) // 2 :]
        assert np.max(np.abs(held - 0.001 * level)) < sigma
        assert held.std() < 0.00025
        assert abs(held.mean() - 0.001 * level) < 0.0001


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
