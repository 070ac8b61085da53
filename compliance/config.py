"""Fixture configs: YAML files under configs/fixtures/, SI units, validated with key paths.

Every error names the file, the key path (``fixtures[2].stiffness.negative``), the value and what
was expected. Unknown keys are errors, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml

from compliance.base import Fixture
from compliance.compliance_fixture import ComplianceFixture
from compliance.errors import ConfigError
from compliance.fixture_set import FixtureSet
from compliance.gains import SignedGains
from compliance.library import line_guidance, orientation_guidance, plane_forbidden_region, point_attractor
from compliance.mesh import MeshSurface
from compliance.region_fixture import Region, RegionFixture
from compliance.surface_fixture import SurfaceFixture
from compliance.surfaces import Plane, Sphere
from core.mesh import TriangleMesh


class _Loader(yaml.SafeLoader):
    """YAML 1.1 reads `1e-3` as a string; engineers write it, so read it as a float."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(\d+(\.\d*)?|\.\d+)[eE][-+]?\d+$"),
    list("-+0123456789."),
)


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file; unreadable or malformed files raise ConfigError naming the line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(str(path), "<file>", str(path), f"a readable file ({exc.strerror})") from exc
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "<document>"
        raise ConfigError(str(path), where, getattr(exc, "problem", str(exc)), "valid YAML") from exc


class Reader:
    """Typed access to a parsed YAML tree; every failure becomes a ConfigError with a key path."""

    def __init__(self, file: str | Path) -> None:
        self.file = str(file)
        self.directory = Path(file).parent

    def fail(self, key: str, value: object, expected: str) -> ConfigError:
        return ConfigError(self.file, key, value, expected)

    def mapping(
        self, value: object, key: str, required: tuple[str, ...], optional: tuple[str, ...]
    ) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, value, "a mapping")
        for name in value:
            if name not in required and name not in optional:
                allowed = ", ".join(required + optional)
                raise self.fail(f"{key}.{name}" if key else str(name), name, f"one of the keys: {allowed}")
        for name in required:
            if name not in value:
                raise self.fail(f"{key}.{name}" if key else name, None, "a value (this key is required)")
        return value

    def number(
        self, value: object, key: str, *, minimum: float | None = None, positive: bool = False
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.fail(key, value, "a finite number")
        if positive and value <= 0:
            raise self.fail(key, value, "a number > 0")
        if minimum is not None and value < minimum:
            raise self.fail(key, value, f"a number >= {minimum:g}")
        return float(value)

    def vector(self, value: object, key: str, size: int = 3) -> np.ndarray:
        if not isinstance(value, list) or len(value) != size:
            raise self.fail(key, value, f"a list of {size} numbers")
        return np.array([self.number(item, f"{key}[{i}]") for i, item in enumerate(value)])

    def matrix(self, value: object, key: str, size: int) -> np.ndarray:
        """A size x size matrix, or `size` numbers meaning its diagonal."""
        if isinstance(value, list) and len(value) == size and all(not isinstance(v, list) for v in value):
            return np.diag(self.vector(value, key, size))
        if not isinstance(value, list) or len(value) != size:
            raise self.fail(key, value, f"a {size}x{size} matrix (list of rows) or {size} diagonal numbers")
        return np.array([self.vector(row, f"{key}[{i}]", size) for i, row in enumerate(value)])

    def boolean(self, value: object, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, value, "true or false")
        return value

    def string(self, value: object, key: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(key, value, "a non-empty string")
        return value

    def rotation(self, value: object, key: str) -> np.ndarray:
        """{rpy: [r, p, y]} (URDF: Rz(y) Ry(p) Rx(r)), {quaternion_xyzw: [...]} or {matrix: ...}."""
        forms = ("rpy", "quaternion_xyzw", "matrix")
        table = self.mapping(value, key, (), forms)
        if len(table) != 1:
            raise self.fail(key, value, "exactly one of rpy, quaternion_xyzw, matrix")
        form, data = next(iter(table.items()))
        where = f"{key}.{form}"
        if form == "rpy":
            return pin.rpy.rpyToMatrix(self.vector(data, where))
        if form == "quaternion_xyzw":
            x, y, z, w = self.vector(data, where, 4)
            if abs(math.sqrt(x * x + y * y + z * z + w * w) - 1.0) > 1e-6:
                raise self.fail(where, data, "a unit quaternion (norm 1 within 1e-6)")
            return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
        rotation = self.matrix(data, where, 3)
        if np.max(np.abs(rotation.T @ rotation - np.eye(3))) > 1e-6 or np.linalg.det(rotation) < 0:
            raise self.fail(where, data, "an orthonormal matrix with determinant +1 (within 1e-6)")
        return rotation

    def frame(self, value: object, key: str) -> tuple[np.ndarray, np.ndarray]:
        table = self.mapping(value, key, (), ("translation", "rotation"))
        translation = self.vector(table.get("translation", [0.0, 0.0, 0.0]), f"{key}.translation")
        rotation = self.rotation(table.get("rotation", {"rpy": [0.0, 0.0, 0.0]}), f"{key}.rotation")
        return rotation, translation

    def signed_gains(self, value: object, key: str) -> SignedGains:
        table = self.mapping(value, key, (), ("negative", "positive"))
        zero = [0.0, 0.0, 0.0]
        return SignedGains(
            self.vector(table.get("negative", zero), f"{key}.negative"),
            self.vector(table.get("positive", zero), f"{key}.positive"),
        )

    def path(self, value: object, key: str) -> Path:
        path = self.directory / self.string(value, key)
        if not path.is_file():
            raise self.fail(key, value, f"an existing file (looked for {path})")
        return path


_COMMON = ("name", "kind", "timeout", "enabled")
_GAIN_KEYS = (
    "stiffness",
    "damping",
    "bias",
    "orientation_stiffness",
    "orientation_damping",
    "torque_bias",
)


def _compliance(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    gains = {g: reader.signed_gains(table.get(g, {}), f"{key}.{g}") for g in _GAIN_KEYS}
    rotation, origin = reader.frame(table.get("position_frame", {}), f"{key}.position_frame")
    orientation_table = reader.mapping(
        table.get("orientation_frame", {}), f"{key}.orientation_frame", (), ("rotation",)
    )
    orientation = reader.rotation(
        orientation_table.get("rotation", {"rpy": [0.0, 0.0, 0.0]}), f"{key}.orientation_frame.rotation"
    )
    return ComplianceFixture(
        name,
        position_rotation=rotation,
        position_origin=origin,
        orientation_rotation=orientation,
        deadband=_nonnegative(reader, table.get("deadband", [0.0, 0.0, 0.0]), f"{key}.deadband"),
        orientation_deadband=_nonnegative(
            reader, table.get("orientation_deadband", [0.0, 0.0, 0.0]), f"{key}.orientation_deadband"
        ),
        timeout_cycles=cycles,
        allow_active=reader.boolean(table.get("allow_active", False), f"{key}.allow_active"),
        **gains,
    )


def _nonnegative(reader: Reader, value: object, key: str) -> np.ndarray:
    vector = reader.vector(value, key)
    if np.any(vector < 0):
        raise reader.fail(key, value, "3 numbers >= 0")
    return vector


def _surface(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    where = f"{key}.surface"
    shapes = reader.mapping(table["surface"], where, (), ("plane", "sphere", "mesh"))
    if len(shapes) != 1:
        raise reader.fail(where, table["surface"], "exactly one of plane, sphere, mesh")
    shape, data = next(iter(shapes.items()))
    where = f"{where}.{shape}"
    surface: Plane | Sphere | MeshSurface
    if shape == "plane":
        plane = reader.mapping(data, where, ("point", "normal"), ())
        normal = reader.vector(plane["normal"], f"{where}.normal")
        if np.linalg.norm(normal) < 1e-12:
            raise reader.fail(f"{where}.normal", plane["normal"], "a non-zero direction")
        surface = Plane(reader.vector(plane["point"], f"{where}.point"), normal)
    elif shape == "sphere":
        sphere = reader.mapping(data, where, ("center", "radius"), ())
        surface = Sphere(
            reader.vector(sphere["center"], f"{where}.center"),
            reader.number(sphere["radius"], f"{where}.radius", positive=True),
        )
    else:
        mesh = reader.mapping(data, where, ("file",), ())
        path = reader.path(mesh["file"], f"{where}.file")
        try:
            surface = MeshSurface(TriangleMesh.load(path))
        except ValueError as exc:
            raise reader.fail(f"{where}.file", mesh["file"], f"a valid triangle mesh ({exc})") from exc
    return SurfaceFixture(
        name,
        surface,
        stiffness=reader.number(table["stiffness"], f"{key}.stiffness", minimum=0.0),
        bias=reader.number(table.get("bias", 0.0), f"{key}.bias", minimum=0.0),
        damping=reader.number(table.get("damping", 0.0), f"{key}.damping", minimum=0.0),
        timeout_cycles=cycles,
    )


def _region(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    rotation, origin = reader.frame(table.get("position_frame", {}), f"{key}.position_frame")
    orientation_table = reader.mapping(
        table.get("orientation_frame", {}), f"{key}.orientation_frame", (), ("rotation",)
    )
    orientation = reader.rotation(
        orientation_table.get("rotation", {"rpy": [0.0, 0.0, 0.0]}), f"{key}.orientation_frame.rotation"
    )
    entries = table["regions"]
    if not isinstance(entries, list) or not entries:
        raise reader.fail(f"{key}.regions", entries, "a non-empty list of regions")
    regions = []
    for index, entry in enumerate(entries):
        where = f"{key}.regions[{index}]"
        region = reader.mapping(entry, where, ("stiffness",), ("damping", "bias", "signs", "halfspaces"))
        signs = reader.vector(region.get("signs", [0] * 6), f"{where}.signs", 6)
        if not np.all(np.isin(signs, (-1.0, 0.0, 1.0))):
            raise reader.fail(f"{where}.signs", region["signs"], "6 values from -1, 0, 1")
        halfspaces = region.get("halfspaces", [])
        if not isinstance(halfspaces, list):
            raise reader.fail(f"{where}.halfspaces", halfspaces, "a list of {normal, offset}")
        normals, offsets = [], []
        for h, item in enumerate(halfspaces):
            half = reader.mapping(item, f"{where}.halfspaces[{h}]", ("normal", "offset"), ())
            normals.append(reader.vector(half["normal"], f"{where}.halfspaces[{h}].normal", 6))
            offsets.append(reader.number(half["offset"], f"{where}.halfspaces[{h}].offset"))
        regions.append(
            Region(
                stiffness=reader.matrix(region["stiffness"], f"{where}.stiffness", 6),
                damping=reader.matrix(region.get("damping", [0.0] * 6), f"{where}.damping", 6),
                bias=reader.vector(region.get("bias", [0.0] * 6), f"{where}.bias", 6),
                signs=signs,
                halfspace_normals=np.array(normals).reshape(-1, 6),
                halfspace_offsets=np.array(offsets),
            )
        )
    return RegionFixture(
        name,
        regions,
        position_rotation=rotation,
        position_origin=origin,
        orientation_rotation=orientation,
        timeout_cycles=cycles,
        allow_active=reader.boolean(table.get("allow_active", False), f"{key}.allow_active"),
    )


def _magnitudes(reader: Reader, table: dict, key: str) -> dict[str, float]:
    return {
        "stiffness": reader.number(table["stiffness"], f"{key}.stiffness", minimum=0.0),
        "damping": reader.number(table.get("damping", 0.0), f"{key}.damping", minimum=0.0),
    }


def _direction(reader: Reader, value: object, key: str) -> np.ndarray:
    vector = reader.vector(value, key)
    if np.linalg.norm(vector) < 1e-12:
        raise reader.fail(key, value, "a non-zero direction")
    return vector


def _point(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    return point_attractor(
        name,
        reader.vector(table["point"], f"{key}.point"),
        timeout_cycles=cycles,
        **_magnitudes(reader, table, key),
    )


def _line(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    return line_guidance(
        name,
        reader.vector(table["point"], f"{key}.point"),
        _direction(reader, table["direction"], f"{key}.direction"),
        timeout_cycles=cycles,
        **_magnitudes(reader, table, key),
    )


def _plane(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    return plane_forbidden_region(
        name,
        reader.vector(table["point"], f"{key}.point"),
        _direction(reader, table["normal"], f"{key}.normal"),
        timeout_cycles=cycles,
        **_magnitudes(reader, table, key),
    )


def _orientation(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    return orientation_guidance(
        name,
        _direction(reader, table["axis"], f"{key}.axis"),
        timeout_cycles=cycles,
        **_magnitudes(reader, table, key),
    )


_Builder = Callable[[Reader, dict, str, str, "int | None"], Fixture]
# kind -> (builder, required keys, optional keys beyond the common ones)
KINDS: dict[str, tuple[_Builder, tuple[str, ...], tuple[str, ...]]] = {
    "compliance": (
        _compliance,
        (),
        (
            "position_frame",
            "orientation_frame",
            "deadband",
            "orientation_deadband",
            "allow_active",
            *_GAIN_KEYS,
        ),
    ),
    "surface": (_surface, ("surface", "stiffness"), ("bias", "damping")),
    "region": (_region, ("regions",), ("position_frame", "orientation_frame", "allow_active")),
    "point": (_point, ("point", "stiffness"), ("damping",)),
    "line": (_line, ("point", "direction", "stiffness"), ("damping",)),
    "plane": (_plane, ("point", "normal", "stiffness"), ("damping",)),
    "orientation": (_orientation, ("axis", "stiffness"), ("damping",)),
}


def timeout_cycles(reader: Reader, value: object, key: str, rate_hz: float) -> int | None:
    """Seconds (or null: never) to whole cycles at `rate_hz`; a fraction of a cycle is an error."""
    if value is None:
        return None
    seconds = reader.number(value, key, minimum=0.0)
    cycles = seconds * rate_hz
    if abs(cycles - round(cycles)) > 1e-6:
        raise reader.fail(key, value, f"a whole number of cycles at {rate_hz:g} Hz ({cycles:g} cycles)")
    return round(cycles)


def _fixture(reader: Reader, entry: object, key: str, rate_hz: float) -> tuple[Fixture, bool]:
    if not isinstance(entry, dict):
        raise reader.fail(key, entry, "a mapping with name and kind")
    kind = entry.get("kind")
    if kind not in KINDS:
        raise reader.fail(f"{key}.kind", kind, f"one of {', '.join(KINDS)}")
    builder, required, optional = KINDS[kind]
    table = reader.mapping(entry, key, ("name", "kind", *required), (*_COMMON, *optional))
    name = reader.string(table["name"], f"{key}.name")
    cycles = timeout_cycles(reader, table.get("timeout"), f"{key}.timeout", rate_hz)
    enabled = reader.boolean(table.get("enabled", True), f"{key}.enabled")
    try:
        return builder(reader, table, key, name, cycles), enabled
    except ConfigError:
        raise
    except ValueError as exc:
        # The constructors validate physics (passivity, frames); report it at this fixture.
        raise reader.fail(key, name, str(exc)) from exc


def parse(
    path: str | Path, document: object, rate_hz: float = 1000.0
) -> tuple[FixtureSet, list[ConfigError]]:
    """Build the fixtures of a parsed document; return the set of good ones and every error."""
    reader = Reader(path)
    errors: list[ConfigError] = []
    fixtures: list[Fixture] = []
    enabled: list[bool] = []
    try:
        top = reader.mapping(document, "", ("fixtures",), ())
        entries = top["fixtures"]
        if not isinstance(entries, list) or not entries:
            raise reader.fail("fixtures", entries, "a non-empty list of fixtures")
    except ConfigError as exc:
        return FixtureSet([]), [exc]
    seen: set[str] = set()
    for index, entry in enumerate(entries):
        key = f"fixtures[{index}]"
        try:
            fixture, on = _fixture(reader, entry, key, rate_hz)
        except ConfigError as exc:
            errors.append(exc)
            continue
        if fixture.name in seen:
            errors.append(reader.fail(f"{key}.name", fixture.name, "a name not used by another fixture"))
            continue
        seen.add(fixture.name)
        fixtures.append(fixture)
        enabled.append(on)
    return FixtureSet(fixtures, enabled), errors


def check(path: str | Path, rate_hz: float = 1000.0) -> list[ConfigError]:
    """Every error of a fixture file (empty when it is valid)."""
    try:
        document = read_yaml(path)
    except ConfigError as exc:
        return [exc]
    return parse(path, document, rate_hz)[1]


def load(path: str | Path, rate_hz: float = 1000.0) -> FixtureSet:
    """The FixtureSet of a fixture file, timeouts in cycles at `rate_hz`; raises the first error."""
    if not (isinstance(rate_hz, int | float) and rate_hz > 0):
        raise ValueError(f"rate_hz: expected a positive rate in Hz, got {rate_hz!r}")
    fixtures, errors = parse(path, read_yaml(path), rate_hz)
    if errors:
        raise errors[0]
    return fixtures
