"""Fixture YAML: shipped configs load, malformed ones name the key, `teleop check` exit codes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import compliance
from compliance import ConfigError
from core.config import Rates
from teleop.cli import main

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "configs" / "fixtures").glob("*.yaml"))

VALID_FLOOR = """
fixtures:
  - name: floor
    kind: compliance
    timeout: 0.1
    stiffness: {negative: [0, 0, -500.0], positive: [0, 0, 0]}
"""


def write(tmp_path: Path, text: str, name: str = "fixture.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_shipped_configs_load_and_cover_every_surface() -> None:
    assert len(SHIPPED) >= 4
    kinds = set()
    for path in SHIPPED:
        fixtures = compliance.load(path)
        assert len(fixtures) >= 1
        kinds |= {type(f).__name__ for f in fixtures}
    assert {"ComplianceFixture", "SurfaceFixture", "RegionFixture"} <= kinds


def test_floor_config_has_the_documented_values() -> None:
    floor = compliance.load(ROOT / "configs/fixtures/floor.yaml")["floor"]
    assert floor.remaining_cycles == 100  # 0.1 s at 1 kHz
    wrench = floor.evaluate(np.array([0, 0, -0.002]), np.eye(3), np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(wrench, [0, 0, 1.0, 0, 0, 0], atol=1e-12)


def test_timeout_follows_the_rate(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_FLOOR)
    assert compliance.load(path, Rates(master_loop_hz=500.0))["floor"].remaining_cycles == 50
    with pytest.raises(ConfigError, match=r"fixtures\[0\]\.timeout.*whole number of cycles"):
        compliance.load(path, Rates(master_loop_hz=333.0))


def test_exponent_without_a_dot_reads_as_a_number(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_FLOOR.replace("-500.0", "-5e2"))
    floor = compliance.load(path)["floor"]
    np.testing.assert_allclose(floor.stiffness.negative, [0, 0, -500.0])


MALFORMED = [
    ("fixtures: [\n  - name: a\n", "line", "invalid YAML"),
    ("fixture: []\n", "fixture", "unknown top-level key"),
    ("fixtures: []\n", "fixtures", "empty list"),
    ("fixtures:\n  - kind: compliance\n", "fixtures[0].name", "missing name"),
    ("fixtures:\n  - name: a\n    kind: springy\n", "fixtures[0].kind", "unknown kind"),
    ("fixtures:\n  - name: a\n    kind: compliance\n    stifness: {}\n", "fixtures[0].stifness", "typo"),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n    stiffness: {negative: [0, 0], positive: [0, 0, 0]}\n",
        "fixtures[0].stiffness.negative",
        "two numbers",
    ),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n    stiffness: {negative: [0, 0, x], positive: [0, 0, 0]}\n",
        "fixtures[0].stiffness.negative[2]",
        "not a number",
    ),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n    stiffness: {negative: [0, 0, 500.0]}\n",
        "fixtures[0]",
        "active stiffness",
    ),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n    timeout: -1\n",
        "fixtures[0].timeout",
        "negative timeout",
    ),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n    position_frame: {rotation: {rpy: [0, 0]}}\n",
        "fixtures[0].position_frame.rotation.rpy",
        "short rpy",
    ),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n"
        "    orientation_frame: {rotation: {quaternion_xyzw: [0, 0, 0, 2]}}\n",
        "fixtures[0].orientation_frame.rotation.quaternion_xyzw",
        "non-unit quaternion",
    ),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n"
        "    position_frame: {rotation: {matrix: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}}\n",
        "fixtures[0].position_frame.rotation.matrix",
        "reflection",
    ),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n    position_frame: {rotation: {rpy: [0, 0, 0], matrix: []}}\n",
        "fixtures[0].position_frame.rotation",
        "two rotation forms",
    ),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n    deadband: [0, -0.1, 0]\n",
        "fixtures[0].deadband",
        "negative",
    ),
    (
        "fixtures:\n  - name: s\n    kind: surface\n    stiffness: 100.0\n",
        "fixtures[0].surface",
        "no surface",
    ),
    (
        "fixtures:\n  - name: s\n    kind: surface\n    stiffness: -100.0\n"
        "    surface: {plane: {point: [0, 0, 0], normal: [0, 0, 1]}}\n",
        "fixtures[0].stiffness",
        "negative magnitude",
    ),
    (
        "fixtures:\n  - name: s\n    kind: surface\n    stiffness: 100.0\n"
        "    surface: {plane: {point: [0, 0, 0], normal: [0, 0, 0]}}\n",
        "fixtures[0].surface.plane.normal",
        "zero normal",
    ),
    (
        "fixtures:\n  - name: s\n    kind: surface\n    stiffness: 100.0\n"
        "    surface: {sphere: {center: [0, 0, 0], radius: 0}}\n",
        "fixtures[0].surface.sphere.radius",
        "zero radius",
    ),
    (
        "fixtures:\n  - name: s\n    kind: surface\n    stiffness: 100.0\n    surface: {mesh: {file: nowhere.obj}}\n",
        "fixtures[0].surface.mesh.file",
        "missing mesh",
    ),
    (
        "fixtures:\n  - name: r\n    kind: region\n    regions:\n      - stiffness: [1, 0, 0, 0, 0]\n",
        "fixtures[0].regions[0].stiffness",
        "five numbers",
    ),
    (
        "fixtures:\n  - name: r\n    kind: region\n    regions:\n      - stiffness: [0, 0, 0, 0, 0, 0]\n"
        "        signs: [0, 0, 2, 0, 0, 0]\n",
        "fixtures[0].regions[0].signs",
        "bad sign",
    ),
    (
        "fixtures:\n  - name: l\n    kind: line\n    point: [0, 0, 0]\n    stiffness: 10.0\n",
        "fixtures[0].direction",
        "missing direction",
    ),
    (
        "fixtures:\n  - name: a\n    kind: point\n    point: [0, 0, 0]\n    stiffness: 1.0\n"
        "  - name: a\n    kind: point\n    point: [0, 0, 0]\n    stiffness: 1.0\n",
        "fixtures[1].name",
        "duplicate name",
    ),
    (
        "fixtures:\n  - name: a\n    kind: point\n    point: [0, 0, 0]\n    stiffness: true\n",
        "fixtures[0].stiffness",
        "bool",
    ),
    (
        "fixtures:\n  - name: a\n    kind: compliance\n    enabled: yes please\n",
        "fixtures[0].enabled",
        "not a bool",
    ),
]


@pytest.mark.parametrize(("text", "key", "why"), MALFORMED, ids=[case[2] for case in MALFORMED])
def test_malformed_file_names_file_and_key(tmp_path: Path, text: str, key: str, why: str) -> None:
    path = write(tmp_path, text)
    errors = compliance.check(path)
    assert errors, why
    message = str(errors[0])
    assert message.startswith(str(path))
    assert f": {key}" in message, message
    assert "expected" in message
    with pytest.raises(ConfigError):
        compliance.load(path)


def test_every_error_of_a_file_is_reported(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "fixtures:\n  - name: a\n    kind: springy\n  - name: b\n    kind: point\n    point: [0, 0]\n    stiffness: 1.0\n",
    )
    keys = [error.key for error in compliance.check(path)]
    assert keys == ["fixtures[0].kind", "fixtures[1].point"]


def test_teleop_check_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", *map(str, SHIPPED)]) == 0
    out = capsys.readouterr().out
    assert out.count("OK ") == len(SHIPPED)
    broken = write(tmp_path, MALFORMED[6][0])
    assert main(["check", str(SHIPPED[0]), str(broken)]) == 1
    out = capsys.readouterr().out
    assert f"OK {SHIPPED[0]}" in out
    assert "ERROR" in out and "fixtures[0].stiffness.negative" in out


def test_teleop_grid_prints_the_floor(capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(
            [
                "grid",
                str(ROOT / "configs/fixtures/floor.yaml"),
                "--start",
                "-0.002",
                "--stop",
                "0.002",
                "--steps",
                "3",
            ]
        )
        == 0
    )
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[2:]]
    assert [float(row[5]) for row in rows] == pytest.approx([1.0, 0.0, -0.1])


def test_teleop_grid_rejects_an_empty_line(capsys: pytest.CaptureFixture[str]) -> None:
    for steps in ("0", "-3"):
        assert main(["grid", str(ROOT / "configs/fixtures/floor.yaml"), "--steps", steps]) == 2
        assert "--steps" in capsys.readouterr().err
