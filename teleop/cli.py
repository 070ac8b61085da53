"""The `teleop` command line: validate configs and inspect fixtures."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import compliance
from compliance.config import read_yaml
from compliance.errors import ConfigError

EXIT_OK = 0
EXIT_INVALID = 1
EXIT_USAGE = 2


def _check_file(path: Path) -> list[ConfigError]:
    try:
        document = read_yaml(path)
    except ConfigError as exc:
        return [exc]
    if isinstance(document, dict) and "fixtures" in document:
        return compliance.config.parse(path, document)[1]
    keys = sorted(document) if isinstance(document, dict) else document
    return [ConfigError(str(path), "<top level>", keys, "a fixture config (top-level key 'fixtures')")]


def command_check(arguments: argparse.Namespace) -> int:
    status = EXIT_OK
    for name in arguments.files:
        errors = _check_file(Path(name))
        if errors:
            status = EXIT_INVALID
            for error in errors:
                print(f"ERROR {error}")
        else:
            print(f"OK {name}")
    return status


def command_grid(arguments: argparse.Namespace) -> int:
    """Print the fixture set's wrench along a line of positions: a quick look at a config."""
    try:
        fixtures = compliance.load(arguments.file)
    except ConfigError as exc:
        print(f"ERROR {exc}", file=sys.stderr)
        return EXIT_INVALID
    axis = "xyz".index(arguments.axis)
    offsets = np.linspace(arguments.start, arguments.stop, arguments.steps)
    positions = np.tile(np.asarray(arguments.origin, dtype=float), (len(offsets), 1))
    positions[:, axis] += offsets
    rotations = np.broadcast_to(np.eye(3), (len(offsets), 3, 3)).copy()
    zeros = np.zeros_like(positions)
    print(f"{arguments.file}: fixtures {', '.join(fixtures.names)}; wrench along {arguments.axis} at rest")
    header = ("x [mm]", "y [mm]", "z [mm]", "fx [N]", "fy [N]", "fz [N]")
    print(" ".join(f"{title:>9}" for title in header), f"{'|tau| [N m]':>12}")
    # The field itself: timeouts are neither consulted nor counted.
    wrenches = fixtures.evaluate_many(positions, rotations, zeros, zeros, count_timeout=False)
    for position, wrench in zip(positions, wrenches, strict=True):
        x, y, z = position * 1e3
        fx, fy, fz = wrench[:3]
        print(f"{x:9.3f} {y:9.3f} {z:9.3f} {fx:9.4f} {fy:9.4f} {fz:9.4f} {np.linalg.norm(wrench[3:]):12.5f}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="teleop", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    check = commands.add_parser("check", help="validate config files")
    check.add_argument("files", nargs="+", metavar="FILE")
    check.set_defaults(run=command_check)
    grid = commands.add_parser("grid", help="tabulate a fixture file's wrench along a line")
    grid.add_argument("file", metavar="FILE")
    grid.add_argument("--axis", choices=("x", "y", "z"), default="z")
    grid.add_argument("--origin", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "Z"))
    grid.add_argument("--start", type=float, default=-0.005, help="m")
    grid.add_argument("--stop", type=float, default=0.005, help="m")
    grid.add_argument("--steps", type=int, default=11)
    grid.set_defaults(run=command_grid)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    arguments = build_parser().parse_args(argv)
    return arguments.run(arguments)


if __name__ == "__main__":
    sys.exit(main())
