"""Layered tissue (`sim.tissues`, docs/tissue.md "Layers"): a membrane on its Hunt-Crossley
substrate, forces that add, a channel per tissue, the single key as a one-entry list, the
admission against the stiffest layers, and every new key's error."""

from __future__ import annotations

import copy
import hashlib
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import SESSIONS

from core.config import ConfigError
from sims.config import parse_sim
from sims.contact import HuntCrossleyParams, SlabContact, SubstrateParams
from sims.robots import make_steady_hand
from sims.sensor import SensorModel, SensorParams
from sims.slave import SlaveSide
from sims.world import World
from teleop.admission import SAFETY_MARGIN, _tissue_compliance, _tissue_compliances, admit
from teleop.session import load_session, run_session
from teleop.trace import read_events, read_trace

PEEL = yaml.safe_load((SESSIONS / "membrane_peel.yaml").read_text())
# The shipped flap (front 1 mm under the tip, path along +x) without its substrate: each test
# adds the layers it is about.
MEMBRANE = {key: value for key, value in PEEL["sim"]["tissue"].items() if key != "substrate"}
QUIET = SensorParams.isotropic(noise=0.0)
HOME_TIP_Z = 0.25 - 0.08 - 0.025  # the steady hand's tip with a 25 mm shaft (sims/urdf.py)


def _peel_with(tmp_path: Path, sim_changes: dict, stem: str = "layers", drop=("tissue",)) -> Path:
    """The shipped peel with `sim` keys replaced (and `drop` removed), written to tmp_path."""
    document = copy.deepcopy(PEEL)
    for key in drop:
        document["sim"].pop(key, None)
    document["sim"].update(sim_changes)
    path = tmp_path / f"{stem}.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


def _sim(tissues: object, key: str = "tissues") -> dict:
    return {
        "robot": {"kind": "steady_hand", "tool": {"shaft_length": 0.025}},
        "tip_sensor": {"noise": 0.0},
        key: tissues,
    }


# --- the substrate's law -----------------------------------------------------------------------


def test_the_substrate_defaults_to_hertz_on_the_retina() -> None:
    # F = (4/3) E / (1 - nu^2) sqrt(R) d^1.5 with E = 20 kPa (Jones et al. 1992), nu = 0.5, and
    # the 0.45 mm tip bead: 4/3 x 26,666.7 Pa x 0.0212132 m^0.5 = 754.247 N/m^1.5.
    params = SubstrateParams()
    assert params.stiffness == pytest.approx(4.0 / 3.0 * 2e4 / 0.75 * math.sqrt(0.00045), rel=1e-12)
    assert params.stiffness == pytest.approx(754.247, abs=1e-3)
    assert params.exponent == 1.5
    assert params.depth_at(0.007) == pytest.approx((0.007 / 754.2472) ** (2 / 3), rel=1e-6)  # 0.44 mm


def _pressed(tissues: list[dict], depth_below: float, steps: int = 1500) -> SlaveSide:
    """The steady hand held still, its tip `depth_below` m under the front's plane."""
    for entry in tissues:
        entry["front"] = [0.0005, 0.0, HOME_TIP_Z + depth_below]
    side = parse_sim(_sim(tissues), "layers.yaml").build()
    for _ in range(steps):
        side.step()
    return side


def test_pressing_through_the_membrane_senses_the_substrate_hunt_crossley_force() -> None:
    k = 754.2472332656507
    membrane = {**MEMBRANE, "substrate": {"stiffness": k, "damping": 0.0}}
    side = _pressed([membrane], depth_below=0.0005)
    flap, substrate = side.tissues
    depth = HOME_TIP_Z + 0.0005 - side.robot.tip_point()[2]  # under the plane z = front z
    expected = k * depth**1.5  # hand-computed: Hunt-Crossley at rest, no rate term
    assert expected > 0.008  # 8.4 mN at 0.5 mm
    assert substrate.depth == pytest.approx(depth, abs=1e-12)
    # The flap (its grasp at the tip) is slack: what the tip sensor reads is the substrate.
    assert flap.tension < 1e-6
    assert side.tip_force_sensed[2] == pytest.approx(-expected, abs=0.05e-3)
    assert np.all(np.abs(side.tip_force_sensed[:2]) < 0.05e-3)
    side.world.close()
    # Without the substrate the tip passes through at no force: the layer is what pushes.
    bare = _pressed([dict(MEMBRANE)], depth_below=0.0005)
    assert np.linalg.norm(bare.tip_force_sensed) < 0.05e-3
    bare.world.close()


def test_two_layers_forces_add() -> None:
    # Two slabs through points 0.3 mm and 0.6 mm above the tip (normals +z and +x tilted):
    # the tool feels the sum of each Hunt-Crossley force, exactly as the floats add.
    with World() as world:
        robot = make_steady_hand(world)
        tip = robot.tip_point()
        params = HuntCrossleyParams(damping=0.0)
        tilted = np.array([0.6, 0.0, 0.8])
        first = SlabContact(tip + [0.0, 0.0, 0.0003], [0.0, 0.0, 1.0], params)
        second = SlabContact(tip + 0.0006 * tilted, tilted, params)
        side = SlaveSide(
            world, robot, [first, second], SensorModel(QUIET, 0, 1e-3), SensorModel(QUIET, 1, 1e-3)
        )
        for _ in range(1500):
            side.step()
        on_tool = first.force_magnitude * first.normal + second.force_magnitude * second.normal
        np.testing.assert_allclose(side.tissue_force, -on_tool, rtol=1e-15, atol=0)
        for slab in (first, second):
            assert slab.force_magnitude == pytest.approx(params.stiffness * slab.depth**1.5, rel=1e-12)
            assert slab.force_magnitude > 1e-3  # both pressed
        np.testing.assert_allclose(side.tip_force_sensed, -on_tool, atol=0.05e-3)
        with pytest.raises(AttributeError, match="2 tissues"):
            _ = side.tissue  # one layer is never read as all of them


# --- the session: channels, events, the single key ----------------------------------------------


def _digests(path: Path) -> dict[str, str]:
    channels = read_trace(path)
    return {
        name: hashlib.sha256(ticks.tobytes() + np.ascontiguousarray(values).tobytes()).hexdigest()
        for name, (ticks, values) in channels.items()
        if name != "controller/solve_us"  # wall-clock time
    }


def test_the_single_key_gives_the_trace_of_a_one_entry_list(tmp_path: Path) -> None:
    single = load_session(_peel_with(tmp_path, {"tissue": MEMBRANE}, "single", drop=()))
    listed = load_session(_peel_with(tmp_path, {"tissues": [MEMBRANE]}, "listed"))
    run_session(single, tmp_path / "single.rrd", duration=0.5)
    run_session(listed, tmp_path / "listed.rrd", duration=0.5)
    digests = _digests(tmp_path / "single.rrd")
    assert "tissue/peel" in digests and "plots/peel/length_mm" in digests
    assert digests == _digests(tmp_path / "listed.rrd")


def test_each_layer_records_its_channels_and_its_tear(tmp_path: Path) -> None:
    # A named membrane on its substrate and an unnamed slab 0.2 mm under the tip: three records.
    # Without the limit the shipped script tears the flap at its patch (docs/tissue.md): the
    # tear is its own event, named.
    ilm = {**MEMBRANE, "name": "ilm", "substrate": {}}
    slab = {"kind": "slab", "point": [0.0, 0.0, 0.1402], "normal": [0, 0, 1]}
    path = _peel_with(tmp_path, {"tissues": [ilm, slab]}, "layers")
    document = yaml.safe_load(path.read_text())
    document["scaling"]["limit"] = None  # a tear needs the force the limit would hold back
    path.write_text(yaml.safe_dump(document))
    config = load_session(path)
    record: dict = {}
    summary = run_session(config, tmp_path / "layers.rrd", record=record)
    channels = read_trace(tmp_path / "layers.rrd")
    for entity, width in (("tissue/ilm/peel", 5), ("tissue/ilm/substrate", 2), ("tissue/contact", 2)):
        assert channels[entity][1].shape[1] == width
    for plot in ("plots/ilm/peel/length_mm", "plots/ilm/substrate/force_mN", "plots/contact/force_mN"):
        assert plot in channels
    assert "tissue/peel" not in channels  # the named membrane's record is under its name
    # The slab pushes the tip up from the start (0.2 mm deep: 0.9 mN), until the lift leaves it.
    contact = record["tissue/contact"]
    assert contact[0, 0] > 0.0 and contact[0, 1] > 0.0
    # The tear: one event naming the layer, and the summary's figures under the name.
    tears = [text for _, text in read_events(tmp_path / "layers.rrd") if "torn" in text]
    assert len(tears) == 1 and tears[0].startswith("ilm: membrane torn")
    assert summary["ilm_tears"] == 1 and summary["tears"] == 1
    # The substrate's peak is its record's (the lift never presses it: 0 here, and the record says so).
    assert summary["ilm_substrate_peak_force_n"] == pytest.approx(
        channels["tissue/ilm/substrate"][1][:, 1].max()
    )
    assert "ilm_peeled_length_m" in summary and summary["peeled_length_m"] is None


def test_the_layers_labels_go_to_the_trace(tmp_path: Path) -> None:
    from teleop.session.channels import frame_layout, series_names

    ilm = {**MEMBRANE, "name": "ilm", "substrate": {}}
    side = parse_sim(_sim([ilm, {"kind": "sphere", "center": [0, 0, 0.1], "radius": 0.01}]), "s.yaml").build()
    layout = dict(frame_layout(side.tissues, False))
    names = series_names(side.tissues)
    assert (
        layout["tissue/ilm/peel"] == 5
        and layout["tissue/ilm/substrate"] == 2
        and layout["tissue/contact"] == 2
    )
    assert names["tissue/ilm/peel"][0] == "peeled length [m]"
    assert names["tissue/ilm/substrate"] == ["depth [m]", "force [N]"]
    side.world.close()


# --- admission -----------------------------------------------------------------------------------


def test_admission_takes_every_layer_the_tip_can_touch(tmp_path: Path) -> None:
    substrate = {"stiffness": 754.2472332656507}
    config = load_session(_peel_with(tmp_path, {"tissues": [{**MEMBRANE, "substrate": substrate}]}))
    force = config.scaling.limit.f_max * (1 + SAFETY_MARGIN)
    flap = config.sim.tissues[0].params.stiffness_at(force)
    depth = (force / 754.2472332656507) ** (1 / 1.5)
    retina = 1.5 * 754.2472332656507 * depth**0.5  # dF/dd = n k d^(n-1), hand-computed
    stiffnesses = [impedance.stiffness for impedance in _tissue_compliances(config)]
    assert stiffnesses == pytest.approx([flap, retina, flap + retina], rel=1e-12)
    assert _tissue_compliance(config).stiffness == pytest.approx(flap + retina, rel=1e-12)
    admit(config)  # the retina is soft: the shipped limit holds on it
    # A stiff substrate: the peel's 5 mm/s spring speed keeps no gain margin of 2 against it
    # (the stiffness is the substrate's and the flap's), so the file is refused for the
    # substrate (loading admits it), though the membrane alone is not.
    stiff = _peel_with(tmp_path, {"tissues": [{**MEMBRANE, "substrate": {"stiffness": 1e6}}]}, "stiff")
    with pytest.raises(ConfigError) as caught:
        load_session(stiff)
    assert caught.value.key == "scaling.limit.spring_speed"
    assert "gain margin of 2" in caught.value.expected
    # Left to the session, the spring speed is chosen for it, and the approach is then too fast
    # for the limiter's band.
    stiff = _peel_with(tmp_path, {"tissues": [{**MEMBRANE, "substrate": {"stiffness": 1e6}}]}, "chosen")
    text = stiff.read_text().replace("spring_speed: 0.005", "spring_speed: null")
    stiff.write_text(text)
    with pytest.raises(ConfigError) as caught:
        load_session(stiff)
    assert caught.value.key == "scaling.limit.f_spring"
    assert "N/m raises the force" in caught.value.expected
    admit(load_session(_peel_with(tmp_path, {"tissues": [MEMBRANE]}, "alone")))


# --- config errors ---------------------------------------------------------------------------------


def _line(**substrate) -> dict:
    return {**MEMBRANE, "substrate": substrate}


CIRCLE = {"kind": "membrane", "front": [0.001, 0.0, 0.14], "path": {"circle": [0.0, 0.0, 0.14]}}
SLAB = {"kind": "slab", "point": [0, 0, 0.1], "normal": [0, 0, 1]}
ERRORS = [
    # (the sim section's tissue keys, the key named, a part of what is expected)
    ({"tissue": SLAB, "tissues": [SLAB]}, "sim.tissues", "not both"),
    ({"tissues": SLAB}, "sim.tissues", "a list of tissue entries"),
    ({"tissues": [SLAB, SLAB]}, "sim.tissues[1].name", "tissue/contact is also entry 0's"),
    ({"tissues": [{**SLAB, "name": "a"}, {**SLAB, "name": "a"}]}, "sim.tissues[1].name", "tissue/a/contact"),
    ({"tissues": [{**SLAB, "name": "Left"}]}, "sim.tissues[0].name", "lower-case letters"),
    ({"tissues": [{**SLAB, "name": "peel"}]}, "sim.tissues[0].name", "not one of force"),
    ({"tissues": [{**SLAB, "name": 3}]}, "sim.tissues[0].name", "string"),
    ({"tissue": {**SLAB, "colour": 1}}, "sim.tissue.colour", "one of the keys"),
    ({"tissue": _line(normal=[1, 0, 1])}, "sim.tissue.substrate.normal", "perpendicular to the path's line"),
    ({"tissue": _line(normal=[0, 0, 0])}, "sim.tissue.substrate.normal", "non-zero direction"),
    (
        {"tissue": {**CIRCLE, "substrate": {"normal": [1, 0, 0]}}},
        "sim.tissue.substrate.normal",
        "[0, 0, 1] or",
    ),
    ({"tissue": _line(stiffness=-1.0)}, "sim.tissue.substrate.stiffness", ">= 0"),
    ({"tissue": _line(exponent=0.5)}, "sim.tissue.substrate.exponent", ">= 1"),
    ({"tissue": _line(damping="some")}, "sim.tissue.substrate.damping", "number"),
    ({"tissue": _line(hardness=1.0)}, "sim.tissue.substrate.hardness", "one of the keys"),
    ({"tissue": {**MEMBRANE, "substrate": [1, 2]}}, "sim.tissue.substrate", "a mapping"),
    ({"tissue": {**_line(), "grasp": [0.0, 0.0, 0.1]}}, "sim.tissue.grasp", "outward side"),
    (
        {"tissues": [{**_line(normal=[1, 0, 1]), "name": "ilm"}]},
        "sim.tissues[0].substrate.normal",
        "perpendicular",
    ),
]
PORT_ERRORS = [
    ({"point": [0, 0, 0.1]}, "sim.phantom.port.radius", "this key is required"),
    ({"point": [0, 0, 0.1], "radius": 0.0}, "sim.phantom.port.radius", "> 0"),
    ({"point": [0, 0], "radius": 0.01}, "sim.phantom.port.point", "a list of 3 numbers"),
    ({"point": [0, 0, 0.1], "radius": 0.01, "axis": [0, 0, 0]}, "sim.phantom.port.axis", "non-zero"),
    ({"point": [0, 0, 0.1], "radius": 0.01, "width": 1}, "sim.phantom.port.width", "one of the keys"),
]


@pytest.mark.parametrize(
    ("section", "key", "expected"),
    ERRORS
    + [({"phantom": {"kind": "sinus", "port": port}}, key, expected) for port, key, expected in PORT_ERRORS],
)
def test_every_new_key_is_refused_naming_file_key_value_and_expectation(section, key, expected) -> None:
    with pytest.raises(ConfigError) as caught:
        parse_sim({"robot": {"kind": "steady_hand"}, **section}, "layers.yaml")
    error = caught.value
    assert error.file == "layers.yaml"
    assert error.key == key, error
    assert expected in error.expected, error
    assert f"{key}: got " in str(error)


def test_a_null_substrate_or_port_is_none() -> None:
    config = parse_sim(_sim({**MEMBRANE, "substrate": None}, "tissue"), "s.yaml")
    assert config.tissue.substrate is None and config.tissue.records == ("peel",)
    assert parse_sim({"phantom": {"kind": "sinus", "port": None}}, "s.yaml").phantom.port is None
