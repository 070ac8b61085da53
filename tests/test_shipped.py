"""The shipped configs as package data: found through importlib.resources, named as `teleop list`
prints them, and carried by the wheel (pyproject.toml package-data). The command line reads
configs and traces without loading the physics (no PyBullet build banner)."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from teleop import shipped
from teleop.cli import main
from teleop.trace import TraceRecorder

ROOT = Path(__file__).resolve().parents[1]
BANNER = "pybullet build time"


def test_the_shipped_configs_are_the_package_data_of_teleop() -> None:
    root = shipped.configs_root()
    assert root == resources.files("teleop") / "configs"
    assert root.resolve() == (ROOT / "configs").resolve()  # in a checkout: the repository's configs/
    files = sorted((ROOT / "configs").glob("*/*.yaml"))
    configs = shipped.shipped()
    assert len(configs) == len(files)  # one name per file: no two folders share a name
    assert sorted(path.resolve() for path in configs.values()) == sorted(path.resolve() for path in files)
    sessions = sorted(path.stem for path in (ROOT / "configs" / "sessions").glob("*.yaml"))
    assert list(configs)[: len(sessions)] == sessions


def test_the_wheel_carries_every_shipped_file() -> None:
    """Each file under configs/ (YAML and the meshes they load) matches a package-data pattern of
    `teleop`, so a non-editable install has it."""
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    carried = {path.resolve() for pattern in patterns["teleop"] for path in (ROOT / "teleop").glob(pattern)}
    shipped_files = {path.resolve() for path in (ROOT / "configs").rglob("*") if path.is_file()}
    assert shipped_files and shipped_files <= carried


def test_the_wheel_carries_every_package() -> None:
    """Every folder of the six packages that is a Python package is found by the packaging's
    `find` patterns, so a non-editable install imports all of it."""
    from setuptools import find_packages

    include = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    found = set(find_packages(where=str(ROOT), include=include["include"]))
    packages = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for top in ("core", "compliance", "scaling", "sims", "haptics", "teleop")
        for init in (ROOT / top).rglob("__init__.py")
    }
    assert "teleop.controller.constraints" in packages
    assert packages == found


def test_a_config_is_named_by_path_or_by_its_shipped_name(tmp_path: Path) -> None:
    peel = shipped.configs_root() / "sessions" / "membrane_peel.yaml"
    assert shipped.resolve("membrane_peel") == peel
    assert shipped.resolve("membrane_peel.yaml") == peel
    assert shipped.resolve("floor") == shipped.configs_root() / "fixtures" / "floor.yaml"
    own = tmp_path / "membrane_peel.yaml"
    own.write_text("session: {}\n")
    assert shipped.resolve(str(own)) == own  # a file given by path is that file
    for wrong in ("membrane", "sessions/membrane_peel", str(tmp_path / "membrane_peel")):
        with pytest.raises(shipped.UnknownConfigError) as error:
            shipped.resolve(wrong)
        assert str(error.value).startswith(f"{wrong}: no such file and no shipped config of that name")
        assert error.value.names == list(shipped.shipped())


def test_run_and_check_take_a_shipped_name(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "membrane_peel", "teleop_slab"]) == 0
    assert capsys.readouterr().out == "OK membrane_peel\nOK teleop_slab\n"
    assert main(["run", "membrane_pel"]) == 1
    error = capsys.readouterr().err
    assert "membrane_pel: no such file and no shipped config of that name" in error
    assert (
        "freehand_path_tracing, guided_circular_peel, guided_strip_peel, membrane_peel, sinus_boundary_push,"
        " sinus_forbidden_region, skull_path_tracing, surface_following, suturing_fixtures, suturing_manual,"
        " tissue_force_protocol, floor" in error
    )
    assert main(["check", "membrane_pel"]) == 1


def _cli(*arguments: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "teleop.cli", *arguments],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_commands_without_physics_do_not_load_pybullet(tmp_path: Path) -> None:
    recorder = TraceRecorder(tmp_path / "t.rrd", 4, 0.001)
    recorder.channel("tissue/force", 3)[:] = np.zeros((4, 3))
    trace = recorder.close(4)
    listing = _cli("list")
    assert listing.returncode == 0 and listing.stdout.startswith("freehand_path_tracing ")
    check = _cli("check", "membrane_peel", "sinus_forbidden_region")
    assert check.returncode == 0
    reported = _cli("report", str(trace))
    assert reported.returncode == 0
    for result in (listing, check, reported):
        assert BANNER not in result.stdout + result.stderr


def test_run_json_prints_the_summary_alone(tmp_path: Path) -> None:
    """The physics is loaded with stdout silenced: its banner does not precede the JSON line."""
    run = _cli("run", "membrane_peel", "--duration", "0.05", "--json", "--trace", str(tmp_path / "t.rrd"))
    assert run.returncode == 0
    assert json.loads(run.stdout)["session"] == "membrane_peel"  # the whole of stdout is one JSON
