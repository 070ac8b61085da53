"""The `sim:` session section: builds a working slave side; errors name the key."""

from __future__ import annotations

import numpy as np
import pytest

from sims.config import parse_sim
from sims.errors import SimConfigError
from sims.membrane import PeelableMembrane


def test_slab_session_builds_and_senses() -> None:
    config = parse_sim(
        {
            "seed": 3,
            "robot": {"kind": "steady_hand", "tool": {"shaft_length": 0.025}},
            "tip_sensor": {"noise": 0.0},
            "tissue": {"kind": "slab", "point": [0, 0, 0.1455], "normal": [0, 0, 1]},
        },
        "session.yaml",
    )
    side = config.build()
    for _ in range(1000):
        side.step()
    # Tip at 0.25 - 0.08 - 0.025 = 0.145 m: 0.5 mm into the slab.
    assert side.tissue.depth == pytest.approx(0.0005, abs=2e-6)
    assert side.tip_force_sensed[2] == pytest.approx(-side.tissue.force_magnitude, abs=5e-5)
    side.world.close()


def test_membrane_session_grasps_at_the_tip() -> None:
    config = parse_sim(
        {
            "robot": {"kind": "arm"},
            "tissue": {
                "kind": "membrane",
                "front": [0.612, 0.0, 0.30],
                "path": {"circle": [0.608, 0.0, 0.30]},
                "adhesion_soft": 0.002,
            },
        },
        "session.yaml",
    )
    side = config.build()
    assert isinstance(side.tissue, PeelableMembrane)
    np.testing.assert_allclose(
        side.tissue.free_length, np.linalg.norm(side.robot.tip_point() - [0.612, 0, 0.30])
    )
    side.world.close()


@pytest.mark.parametrize(
    ("section", "key"),
    [
        ({"robot": {"kind": "davinci"}}, "sim.robot.kind"),
        ({"robot": {"tool": {"shaft_diameter": -1.0}}}, "sim.robot.tool.shaft_diameter"),
        ({"robot": {"tool": {"shaft_diam": 0.001}}}, "sim.robot.tool.shaft_diam"),
        ({"world": {"timestep": 0.1}}, "sim.world.timestep"),
        ({"tip_sensor": {"noise": "low"}}, "sim.tip_sensor.noise"),
        ({"tip_sensor": {"dropout_probability": 2.0}}, "sim.tip_sensor.dropout_probability"),
        ({"tissue": {"kind": "jelly"}}, "sim.tissue.kind"),
        ({"tissue": {"kind": "slab", "point": [0, 0], "normal": [0, 0, 1]}}, "sim.tissue.point"),
        ({"tissue": {"kind": "slab", "point": [0, 0, 0], "normal": [0, 0, 0]}}, "sim.tissue.normal"),
        ({"tissue": {"kind": "sphere", "center": [0, 0, 0], "radius": 0}}, "sim.tissue.radius"),
        (
            {"tissue": {"kind": "membrane", "front": [0, 0, 0], "path": {"spiral": [0, 0, 1]}}},
            "sim.tissue.path.spiral",
        ),
        (
            {
                "tissue": {
                    "kind": "membrane",
                    "front": [0, 0, 0],
                    "path": {"line": [1, 0, 0]},
                    "tensile_strength": 0.001,
                }
            },
            "sim.tissue.tensile_strength",
        ),
        (
            {
                "tissue": {
                    "kind": "membrane",
                    "front": [0, 0, 0],
                    "path": {"line": [1, 0, 0]},
                    "toe_curvature": 2e6,
                }
            },
            "sim.tissue.toe_curvature",
        ),
        *(
            (
                {
                    "tissue": {
                        "kind": "membrane",
                        "front": [0, 0, 0],
                        "path": {"line": [1, 0, 0]},
                        "adhesion_field": f,
                    }
                },
                k,
            )
            for f, k in (
                ({"cv": -0.1}, "sim.tissue.adhesion_field.cv"),
                ({"correlation_length": 1e-9}, "sim.tissue.adhesion_field.correlation_length"),
                (
                    {"extent": 10.0, "correlation_length": 1e-5},
                    "sim.tissue.adhesion_field.correlation_length",
                ),
                ({"patches": {"position": 0.0}}, "sim.tissue.adhesion_field.patches"),
                ({"patches": [{"factor": 0.0}]}, "sim.tissue.adhesion_field.patches[0].factor"),
                ({"patches": [{"width": 0.001}]}, "sim.tissue.adhesion_field.patches[0].width"),
                ({"patches": [None]}, "sim.tissue.adhesion_field.patches[0]"),
                ({"patches": [{"factor": 2.0}] * 65}, "sim.tissue.adhesion_field.patches"),
                ({"spread": 0.1}, "sim.tissue.adhesion_field.spread"),
            )
        ),
        ({"phantom": {"kind": "liver"}}, "sim.phantom.kind"),
        ({"seed": -1}, "sim.seed"),
        ({"robots": {}}, "sim.robots"),
    ],
)
def test_errors_name_the_key(section: dict, key: str) -> None:
    with pytest.raises(SimConfigError) as raised:
        parse_sim(section, "session.yaml")
    assert raised.value.key == key, str(raised.value)
    assert str(raised.value).startswith(f"session.yaml: {key}: got")
