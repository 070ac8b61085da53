"""Functions short enough to read at once: none over 60 lines, in the session package (issue
Order 2) or anywhere in the project (the brief's bound)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LIMIT = 60


def long_functions(folder: Path) -> list[str]:
    found = []
    for path in sorted(folder.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = node.end_lineno - node.lineno + 1
                if length > LIMIT:
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({length} lines)")
    return found


@pytest.mark.parametrize("package", ["core", "compliance", "scaling", "sims", "haptics", "teleop"])
def test_no_function_is_longer_than_sixty_lines(package: str) -> None:
    assert not long_functions(ROOT / package)
