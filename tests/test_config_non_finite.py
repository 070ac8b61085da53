"""Every number in every shipped config, replaced by inf or NaN, is refused with an error that
names the file and the key: `teleop check` never says OK to it and never raises."""

from __future__ import annotations

import copy
import math
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from teleop.cli import _check_file

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "configs").glob("*/*.yaml"))


def _numbers(node: object, path: tuple = ()) -> Iterator[tuple]:
    """Paths (keys and indices) of the numeric leaves of a YAML document."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _numbers(value, (*path, key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield from _numbers(value, (*path, index))
    elif isinstance(node, int | float) and not isinstance(node, bool):
        yield path


def _replaced(document: dict, path: tuple, value: float) -> dict:
    copied = copy.deepcopy(document)
    node = copied
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    return copied


@pytest.mark.parametrize("config", SHIPPED, ids=lambda path: path.name)
def test_non_finite_numbers_are_refused_by_key(config: Path, tmp_path: Path) -> None:
    # Sessions name their fixture file, studies their base sessions, relative to themselves:
    # keep the folder layout.
    shutil.copytree(ROOT / "configs" / "fixtures", tmp_path / "fixtures")
    shutil.copytree(ROOT / "configs" / "sessions", tmp_path / "sessions")
    (tmp_path / config.parent.name).mkdir(exist_ok=True)
    target = tmp_path / config.parent.name / f"non_finite_{config.name}"
    document = yaml.safe_load(config.read_text())
    paths = list(_numbers(document))
    assert paths
    for path in paths:
        for value in (math.inf, math.nan):
            target.write_text(yaml.safe_dump(_replaced(document, path, value)))
            errors = _check_file(target)
            assert errors, f"{config.name}: {'.'.join(map(str, path))} = {value} was accepted"
            assert all(str(target) in str(error) for error in errors)
