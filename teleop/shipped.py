"""The configs shipped with the package (`teleop list`), found as package data.

They live in the repository's `configs/` (sessions/, fixtures/ and the meshes the fixtures load,
studies/);
`teleop/configs` links there, so the same `importlib.resources` lookup finds them in a checkout
and in an installed wheel, which carries them as `teleop/configs/...` (pyproject.toml
package-data). A shipped config is named by its file name without `.yaml` (`membrane_peel`).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

FOLDERS = ("sessions", "fixtures", "studies")
KINDS = {"sessions": "session", "fixtures": "fixture", "studies": "study"}  # what `teleop list` calls each


class UnknownConfigError(ValueError):
    """A config argument that is neither a file nor the name of a shipped config."""

    def __init__(self, argument: str, names: list[str]) -> None:
        self.argument = argument
        self.names = names
        what = "is a directory" if Path(argument).is_dir() else "no such file"
        super().__init__(
            f"{argument}: {what} and no shipped config of that name;"
            f" expected a config file or one of: {', '.join(names)}"
        )


def configs_root() -> Path:
    """The folder of the shipped configs, on the file system (a session resolves its fixture and
    mesh files relative to itself, so they must be files, not zip members)."""
    root = resources.files("teleop").joinpath("configs")
    if not isinstance(root, Path) or not root.is_dir():
        raise FileNotFoundError(f"the shipped configs are not installed as files (looked in {root})")
    return root


def shipped() -> dict[str, Path]:
    """Name -> file of every shipped config, sessions first, then fixtures and studies, each folder
    sorted."""
    root = configs_root()
    return {path.stem: path for folder in FOLDERS for path in sorted((root / folder).glob("*.yaml"))}


def resolve(argument: str) -> Path:
    """The file a `teleop run` / `teleop check` argument names: an existing path as given, else
    the shipped config of that name (with or without `.yaml`)."""
    path = Path(argument)
    if path.is_file():
        return path
    configs = shipped()
    name = argument.removesuffix(".yaml")
    if name in configs and path.parent == Path("."):
        return configs[name]
    raise UnknownConfigError(argument, list(configs))
