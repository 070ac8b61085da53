"""Fixture configs: YAML files under configs/fixtures/, SI units, validated with key paths.

Every error names the file, the key path (``fixtures[2].stiffness.negative``), the value and what
was expected. Unknown keys are errors, so a typo never silently falls back to a default.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from compliance.base import Fixture
from compliance.compliance_fixture import ComplianceFixture
from compliance.fixture_set import FixtureSet
from compliance.gains import SignedGains
from compliance.library import line_guidance, orientation_guidance, plane_forbidden_region, point_attractor
from compliance.mesh import MeshSurface
from compliance.region_fixture import Region, RegionFixture
from compliance.surface_fixture import SurfaceFixture
from compliance.surfaces import Plane, Sphere
from core import schema as js
from core.config import DEFAULT_RATES, ConfigError, Kinds, Rates, Reader, read_yaml
from core.mesh import TriangleMesh


def _signed_gains(reader: Reader, value: object, key: str) -> SignedGains:
    table = reader.mapping(value, key, (), ("negative", "positive"))
    zero = [0.0, 0.0, 0.0]
    return SignedGains(
        reader.vector(table.get("negative", zero), f"{key}.negative"),
        reader.vector(table.get("positive", zero), f"{key}.positive"),
    )


_GAIN_KEYS = (
    "stiffness",
    "damping",
    "bias",
    "orientation_stiffness",
    "orientation_damping",
    "torque_bias",
)


def _orientation_frame(reader: Reader, table: dict, key: str) -> np.ndarray:
    frame = reader.mapping(table.get("orientation_frame", {}), f"{key}.orientation_frame", (), ("rotation",))
    rotation = frame.get("rotation", {"rpy": [0.0, 0.0, 0.0]})
    return reader.rotation(rotation, f"{key}.orientation_frame.rotation")


def _compliance(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    gains = {g: _signed_gains(reader, table.get(g, {}), f"{key}.{g}") for g in _GAIN_KEYS}
    rotation, origin = reader.frame(table.get("position_frame", {}), f"{key}.position_frame")
    orientation = _orientation_frame(reader, table, key)
    return ComplianceFixture(
        name,
        position_rotation=rotation,
        position_origin=origin,
        orientation_rotation=orientation,
        deadband=reader.nonnegative(table.get("deadband", [0.0, 0.0, 0.0]), f"{key}.deadband"),
        orientation_deadband=reader.nonnegative(
            table.get("orientation_deadband", [0.0, 0.0, 0.0]), f"{key}.orientation_deadband"
        ),
        timeout_cycles=cycles,
        allow_active=reader.boolean(table.get("allow_active", False), f"{key}.allow_active"),
        **gains,
    )


def _surface(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    shape, data = reader.one_of(table["surface"], f"{key}.surface", ("plane", "sphere", "mesh"))
    where = f"{key}.surface.{shape}"
    surface: Plane | Sphere | MeshSurface
    if shape == "plane":
        plane = reader.mapping(data, where, ("point", "normal"), ())
        normal = reader.direction(plane["normal"], f"{where}.normal")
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
    orientation = _orientation_frame(reader, table, key)
    entries = reader.sequence(table["regions"], f"{key}.regions", "regions", empty=False)
    regions = []
    for index, entry in enumerate(entries):
        where = f"{key}.regions[{index}]"
        region = reader.mapping(entry, where, ("stiffness",), ("damping", "bias", "signs", "halfspaces"))
        signs = reader.vector(region.get("signs", [0] * 6), f"{where}.signs", 6)
        if not np.all(np.isin(signs, (-1.0, 0.0, 1.0))):
            raise reader.fail(f"{where}.signs", region["signs"], "6 values from -1, 0, 1")
        halfspaces = reader.sequence(region.get("halfspaces", []), f"{where}.halfspaces", "{normal, offset}")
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
        reader.direction(table["direction"], f"{key}.direction"),
        timeout_cycles=cycles,
        **_magnitudes(reader, table, key),
    )


def _plane(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    return plane_forbidden_region(
        name,
        reader.vector(table["point"], f"{key}.point"),
        reader.direction(table["normal"], f"{key}.normal"),
        timeout_cycles=cycles,
        **_magnitudes(reader, table, key),
    )


def _orientation(reader: Reader, table: dict, key: str, name: str, cycles: int | None) -> Fixture:
    return orientation_guidance(
        name,
        reader.direction(table["axis"], f"{key}.axis"),
        timeout_cycles=cycles,
        **_magnitudes(reader, table, key),
    )


def _gains(unit: str) -> js.Schema:
    """`_signed_gains`: signed per-axis gains, one for q_i <= 0 and one for q_i > 0."""
    side = js.vector(3, unit=unit)
    note = "Signed per-axis gains (slide 104): negative is passive; zeros by default."
    return js.mapping({"negative": side, "positive": side}, note=note)


_GAIN_UNITS = ("N/m", "N s/m", "N", "N m/rad", "N m s/rad", "N m")  # of _GAIN_KEYS, in order
# Positive stiffness and damping gains are active: refused unless allow_active is true.
_PASSIVE = {
    "if": {"properties": {"allow_active": {"const": True}}, "required": ["allow_active"]},
    "else": {
        "properties": {
            gain: {"properties": {side: {"items": {"maximum": 0}} for side in ("negative", "positive")}}
            for gain in ("stiffness", "damping", "orientation_stiffness", "orientation_damping")
        }
    },
}
_ORIENTATION_FRAME = js.mapping({"rotation": js.rotation()}, note="The orientation error's frame.")
_FRAMED = {
    "position_frame": js.frame("The position error's frame: its origin and rotation (world)."),
    "orientation_frame": _ORIENTATION_FRAME,
    "allow_active": js.boolean("Accept active (positive) gains."),
}
_STIFFNESS = js.number(minimum=0.0, unit="N/m")
_DAMPING = js.number(minimum=0.0, unit="N s/m")
_SURFACES = {
    "plane": js.mapping({"point": js.vector(unit="m"), "normal": js.direction()}, ("point", "normal")),
    "sphere": js.mapping(
        {"center": js.vector(unit="m"), "radius": js.number(positive=True, unit="m")}, ("center", "radius")
    ),
    "mesh": js.mapping({"file": js.path("A triangle mesh.")}, ("file",)),
}
_HALFSPACE = js.mapping(
    {"normal": js.vector(6), "offset": js.number()}, ("normal", "offset"), note="normal . x <= offset."
)
_REGION = js.mapping(
    {
        "stiffness": js.matrix(6, unit="[N/m, N/rad; N m/m, N m/rad]"),
        "damping": js.matrix(6, unit="per m/s and rad/s"),
        "bias": js.vector(6, unit="N, N m"),
        "signs": {**js.vector(6), "items": {"enum": [-1, 0, 1]}, "description": "-1: x_i <= 0, +1: > 0"},
        "halfspaces": {"type": "array", "items": _HALFSPACE},
    },
    ("stiffness",),
)

# kind -> builder(reader, table, key, name, timeout cycles), the keys' schemas (optional keys:
# those not required) beyond the common ones.
FIXTURES = Kinds(
    "fixture",
    ("name", "kind"),
    ("timeout", "enabled"),
    {
        "name": js.string("Unique in the file."),
        "timeout": js.cycles("Disarmed when not updated for this long (master-loop cycles)."),
        "enabled": js.boolean("Armed at the start (default true)."),
    },
)
FIXTURES.add(
    "compliance",
    _compliance,
    fields={  # in the order an unknown key's message lists them
        "position_frame": _FRAMED["position_frame"],
        "orientation_frame": _ORIENTATION_FRAME,
        "deadband": js.vector(3, unit="m", minimum=0.0),
        "orientation_deadband": js.vector(3, unit="rad", minimum=0.0),
        "allow_active": _FRAMED["allow_active"],
        **{g: _gains(unit) for g, unit in zip(_GAIN_KEYS, _GAIN_UNITS, strict=True)},
    },
    also=_PASSIVE,
)
FIXTURES.add(
    "surface",
    _surface,
    ("surface", "stiffness"),
    fields={
        "surface": js.one_key(_SURFACES),
        "stiffness": _STIFFNESS,
        "bias": js.number(minimum=0.0, unit="N"),
        "damping": _DAMPING,
    },
)
FIXTURES.add(
    "region",
    _region,
    ("regions",),
    fields={"regions": {"type": "array", "items": _REGION, "minItems": 1}, **_FRAMED},
)
_MAGNITUDES = {"stiffness": _STIFFNESS, "damping": _DAMPING}
FIXTURES.add("point", _point, ("point", "stiffness"), fields={"point": js.vector(unit="m"), **_MAGNITUDES})
FIXTURES.add(
    "line",
    _line,
    ("point", "direction", "stiffness"),
    fields={"point": js.vector(unit="m"), "direction": js.direction(), **_MAGNITUDES},
)
FIXTURES.add(
    "plane",
    _plane,
    ("point", "normal", "stiffness"),
    fields={"point": js.vector(unit="m"), "normal": js.direction("The allowed side."), **_MAGNITUDES},
)
FIXTURES.add(
    "orientation",
    _orientation,
    ("axis", "stiffness"),
    fields={
        "axis": js.direction(),
        "stiffness": js.number(minimum=0.0, unit="N m/rad"),
        "damping": js.number(minimum=0.0, unit="N m s/rad"),
    },
)


def schema() -> js.Schema:
    """The JSON Schema of a fixture file. Not described: names used twice, a mesh file that is
    not a triangle mesh, a compliance fixture's frames and gains that break a constructor."""
    entries = {"type": "array", "items": FIXTURES.schema(), "minItems": 1}
    return js.mapping({"fixtures": entries}, ("fixtures",))


def _fixture(reader: Reader, entry: object, key: str, rates: Rates) -> tuple[Fixture, bool]:
    kind, table = FIXTURES.table(reader, entry, key)
    name = reader.string(table["name"], f"{key}.name")
    # The master loop evaluates the fixtures: one timeout cycle per master-loop cycle.
    cycles = reader.cycles(table.get("timeout"), f"{key}.timeout", rates.master_loop_hz)
    enabled = reader.boolean(table.get("enabled", True), f"{key}.enabled")
    try:
        return kind.build(reader, table, key, name, cycles), enabled
    except ConfigError:
        raise
    except ValueError as exc:
        # The constructors validate physics (passivity, frames); report it at this fixture.
        raise reader.fail(key, name, str(exc)) from exc


def parse(
    path: str | Path, document: object, rates: Rates = DEFAULT_RATES, *, reveal: bool = True
) -> tuple[FixtureSet, list[ConfigError]]:
    """Build the fixtures of a parsed document; return the set of good ones and every error.
    Timeouts are counted in master-loop cycles at `rates.master_loop_hz`; `reveal=False` keeps
    the file's values out of the messages."""
    reader = Reader(path, reveal=reveal)
    errors: list[ConfigError] = []
    fixtures: list[Fixture] = []
    enabled: list[bool] = []
    try:
        top = reader.mapping(document, "", ("fixtures",), ())
        entries = reader.sequence(top["fixtures"], "fixtures", "fixtures", empty=False)
    except ConfigError as exc:
        return FixtureSet([]), [exc]
    seen: set[str] = set()
    for index, entry in enumerate(entries):
        key = f"fixtures[{index}]"
        try:
            fixture, on = _fixture(reader, entry, key, rates)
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


def check(path: str | Path, rates: Rates = DEFAULT_RATES) -> list[ConfigError]:
    """Every error of a fixture file (empty when it is valid)."""
    try:
        document = read_yaml(path)
    except ConfigError as exc:
        return [exc]
    return parse(path, document, rates)[1]


def load(path: str | Path, rates: Rates = DEFAULT_RATES, *, reveal: bool = True) -> FixtureSet:
    """The FixtureSet of a fixture file, timeouts in master-loop cycles at `rates`; raises the
    first error. `reveal=False` (a file the user may not have meant: outside the referencing
    config's folder) shows no value until the file has proved to be a fixture file, a mapping
    with a `fixtures` list: another file's contents are never echoed, a fixture file's errors
    still show what was wrong."""
    document = read_yaml(path, reveal=reveal)
    if not reveal:
        reveal = isinstance(document, dict) and isinstance(document.get("fixtures"), list)
    fixtures, errors = parse(path, document, rates, reveal=reveal)
    if errors:
        raise errors[0]
    return fixtures
