"""The package layering of the design: core imports nothing of the project, leaves import only
core, nothing imports teleop."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("core", "compliance", "scaling", "sims", "haptics", "teleop")
ALLOWED = {
    "core": set(),
    "compliance": {"core"},
    "scaling": {"core"},
    "sims": {"core"},
    "haptics": {"core", "compliance", "scaling"},
    "teleop": {"core", "compliance", "scaling", "sims", "haptics"},
}


def project_imports(path: Path, root: Path = ROOT) -> set[str]:
    """The top-level project packages `path` imports, absolute or relative (a relative import
    is resolved against the module's own package: `from .. import x` in teleop/session/a.py is
    teleop; one that climbs out of the repository's packages names the folder it reaches)."""
    found = set()
    folders = path.relative_to(root).parent.parts  # the module's package, as folders
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            base = folders[: len(folders) - (node.level - 1)] if node.level - 1 <= len(folders) else ()
            names = [*base, *(node.module.split(".") if node.module else [])]
            found.add(names[0] if names else "<outside the repository>")
    return found & set(PACKAGES) | ({"<outside the repository>"} & found)


@pytest.mark.parametrize("package", PACKAGES)
def test_imports_flow_down_the_layers(package: str) -> None:
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"{package} has no modules"
    for path in files:
        illegal = project_imports(path) - ALLOWED[package] - {package}
        assert not illegal, f"{path.relative_to(ROOT)} imports {sorted(illegal)}"


def test_relative_imports_are_resolved(tmp_path: Path) -> None:
    # A relative import is checked as what it names: core reaching up into teleop is caught.
    (tmp_path / "core").mkdir()
    module = tmp_path / "core" / "probe.py"
    module.write_text("from ..teleop import cli\nfrom . import so3\nfrom ... import x\n")
    assert project_imports(module, tmp_path) == {"teleop", "core", "<outside the repository>"}
