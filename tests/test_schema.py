"""The config files' JSON Schemas (`teleop schema`): valid draft 2020-12, committed as printed,
met by every shipped file, and agreeing with the loader: known-bad files are refused by both at
the same key, an unknown key anywhere is refused by both, the schema never refuses a file the
loader accepts, and each parameter field's declared bound is the one its constructor checks."""

from __future__ import annotations

import copy
import dataclasses
import io
import math
import shutil
from contextlib import redirect_stdout
from pathlib import Path

import jsonschema
import pytest
import yaml

import compliance
from core.checks import field_bound
from core.config import ConfigError, read_yaml
from haptics import MasterDynamics, PassivityParams, SafetyParams
from scaling.admittance import AdmittanceParams
from scaling.feedback import FeedbackParams
from scaling.force_filter import FilterParams
from scaling.limiting import LimitParams
from scaling.local_minimization import LateralParams
from sims.contact import HuntCrossleyParams
from sims.membrane import MembraneParams
from sims.operator import HandParams
from sims.sensor import AxisParams, SensorParams
from sims.urdf import ToolParams
from sims.world import WorldParams
from teleop import schema
from teleop.cli import main
from teleop.mapping import MappingParams
from teleop.session import load_session

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = {"session": "sessions", "fixtures": "fixtures"}
SHIPPED = [
    (kind, path)
    for kind, folder in FOLDERS.items()
    for path in sorted((ROOT / "configs" / folder).glob("*.yaml"))
]
IDS = [path.name for _, path in SHIPPED]


def validator(kind: str) -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(schema.schema(kind))


def load(kind: str, path: Path) -> None:
    """The project's loader of the file kind (the session's without the run's admission)."""
    if kind == "session":
        load_session(path, admit=False)
    else:
        compliance.load(path)


def key_of(path: list) -> str:
    """A JSON path as the loader's key: fixtures[2].stiffness."""
    key = ""
    for part in path:
        key += f"[{part}]" if isinstance(part, int) else (f".{part}" if key else str(part))
    return key


def schema_keys(kind: str, document: object) -> set[str]:
    """The keys of every leaf error of the document (through oneOf/anyOf branches): a
    `required` error names the missing key, `additionalProperties` the unexpected one."""
    keys: set[str] = set()

    def walk(error: jsonschema.ValidationError) -> None:
        if error.context:
            for sub in error.context:
                walk(sub)
            return
        path = list(error.absolute_path)
        if error.validator == "required":
            path += [name for name in error.validator_value if name not in error.instance][:1]
        if error.validator == "additionalProperties":
            path += [name for name in error.instance if name not in error.schema.get("properties", {})][:1]
        keys.add(key_of(path))

    for error in validator(kind).iter_errors(document):
        walk(error)
    return keys


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    """A copy of configs/ (sessions name fixture files and meshes by relative paths)."""
    shutil.copytree(ROOT / "configs", tmp_path / "configs")
    return tmp_path / "configs"


@pytest.mark.parametrize("kind", list(FOLDERS))
def test_the_committed_schema_is_what_teleop_schema_prints(kind: str) -> None:
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["schema", kind]) == 0
    assert (ROOT / "configs" / "schemas" / f"{kind}.schema.json").read_text() == out.getvalue()


@pytest.mark.parametrize("kind", list(FOLDERS))
def test_the_schema_is_a_valid_draft_2020_12_schema(kind: str) -> None:
    document = schema.schema(kind)
    assert document["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(document)


@pytest.mark.parametrize(("kind", "path"), SHIPPED, ids=IDS)
def test_every_shipped_file_names_and_meets_its_schema(kind: str, path: Path) -> None:
    first = path.read_text().splitlines()[0]
    assert first == f"# yaml-language-server: $schema=../schemas/{kind}.schema.json"
    assert (
        path.parent / first.split("=", 1)[1]
    ).resolve() == ROOT / "configs" / "schemas" / f"{kind}.schema.json"
    assert list(validator(kind).iter_errors(read_yaml(path))) == []


def _set(path: list, value: object):
    def mutate(document: dict) -> None:
        *head, last = path
        for part in head:
            document = document[part]
        document[last] = value

    return mutate


def _delete(path: list):
    def mutate(document: dict) -> None:
        *head, last = path
        for part in head:
            document = document[part]
        del document[last]

    return mutate


# (file, mutation, the key both the loader and the schema must name)
BAD = [
    ("fixtures/guidance.yaml", _set(["fixtures", 0, "stiffness"], -200.0), "fixtures[0].stiffness"),
    (
        "sessions/membrane_peel.yaml",
        _set(["operator", "hand", "stiffness"], -200.0),
        "operator.hand.stiffness",
    ),
    ("sessions/membrane_peel.yaml", _set(["sim", "tissue", "kind"], "jelly"), "sim.tissue.kind"),
    ("fixtures/guidance.yaml", _set(["fixtures", 1, "kind"], "spring"), "fixtures[1].kind"),
    ("fixtures/guidance.yaml", _delete(["fixtures", 0, "stiffness"]), "fixtures[0].stiffness"),
    ("sessions/membrane_peel.yaml", _delete(["operator", "script"]), "operator.script"),
    ("sessions/membrane_peel.yaml", _set(["session", "duration"], "ten"), "session.duration"),
    ("fixtures/guidance.yaml", _set(["fixtures", 0, "point"], [0.0, 0.0]), "fixtures[0].point"),
    (
        "sessions/membrane_peel.yaml",
        _set(["sim", "tip_sensor", "dropout_probability"], 1.5),
        "sim.tip_sensor.dropout_probability",
    ),
    (
        "sessions/membrane_peel.yaml",
        _set(["sim", "tip_sensor", "axial", "noise"], -1.0),
        "sim.tip_sensor.axial.noise",
    ),
    (
        "sessions/membrane_peel.yaml",
        _set(["sim", "tip_sensor", "axial", "gain"], 1.0),
        "sim.tip_sensor.axial.gain",
    ),
    ("sessions/membrane_peel.yaml", _set(["sim", "world"], {"gravity": 9.81}), "sim.world.gravity"),
    ("sessions/membrane_peel.yaml", _set(["master"], {}), "master"),
    (
        "sessions/membrane_peel.yaml",
        _set(["faults"], [{"kind": "non_finite_feedback", "start": 1, "end": 2}]),
        "faults[0].kind",
    ),
    ("sessions/surface_following.yaml", _set(["scaling", "mode"], "cooperative"), "scaling.mode"),
    (
        "sessions/surface_following.yaml",
        _set(["master", "safety"], {"watchdog_cycles": 0}),
        "master.safety.watchdog_cycles",
    ),
    ("sessions/skull_path_tracing.yaml", _set(["controller", "limit_gain"], 1.5), "controller.limit_gain"),
    (
        "sessions/membrane_peel.yaml",
        _set(["operator", "script", 1, "speed"], 0.0),
        "operator.script[1].speed",
    ),
]


@pytest.mark.parametrize(("name", "mutate", "key"), BAD, ids=[f"{n}:{k}" for n, _, k in BAD])
def test_a_bad_file_is_refused_by_the_schema_and_the_loader_at_the_same_key(
    workspace: Path, name: str, mutate, key: str
) -> None:
    path = workspace / name
    kind = "session" if name.startswith("sessions/") else "fixtures"
    document = read_yaml(path)
    mutate(document)
    path.write_text(yaml.safe_dump(document))
    assert key in schema_keys(kind, document)
    with pytest.raises(ConfigError) as caught:
        load(kind, path)
    assert caught.value.key == key


def _mappings(tree: object, path: tuple = ()):
    """The path of every mapping in a parsed document, and its keys."""
    if isinstance(tree, dict):
        yield path, list(tree)
        for name, value in tree.items():
            yield from _mappings(value, (*path, name))
    elif isinstance(tree, list):
        for index, value in enumerate(tree):
            yield from _mappings(value, (*path, index))


def _verdicts(kind: str, path: Path, document: object) -> tuple[bool, bool]:
    """(the loader accepts, the schema accepts) a document written at `path`."""
    path.write_text(yaml.safe_dump(document))
    try:
        load(kind, path)
        loaded = True
    except ConfigError:
        loaded = False
    return loaded, validator(kind).is_valid(document)


def _at(document: dict, path: tuple) -> dict:
    for part in path:
        document = document[part]
    return document


@pytest.mark.parametrize(("kind", "path"), SHIPPED, ids=IDS)
def test_an_unknown_key_anywhere_is_refused_by_both_or_by_neither(
    workspace: Path, kind: str, path: Path
) -> None:
    """Refused by both everywhere but in the solver's own settings (free-form for both)."""
    original, target = read_yaml(path), workspace / path.parent.name / path.name
    disagreements, accepted = [], []
    for where, _ in _mappings(original):
        document = copy.deepcopy(original)
        _at(document, where)["zz_unknown"] = 1.0
        loaded, valid = _verdicts(kind, target, document)
        if loaded != valid:
            disagreements.append(key_of(list(where)))
        if loaded:
            accepted.append(key_of(list(where)))
    assert disagreements == [], "\n".join(disagreements)
    assert all(key.startswith("controller.solver_settings") for key in accepted)


DELETE = object()  # a swap that deletes the key


@pytest.mark.parametrize(("kind", "path"), SHIPPED, ids=IDS)
def test_the_schema_refuses_no_file_the_loader_accepts(workspace: Path, kind: str, path: Path) -> None:
    """Every key deleted, every value swapped for null, another type or an extreme number:
    whatever the loader accepts, the schema accepts (it may be looser, never stricter)."""
    original, target = read_yaml(path), workspace / path.parent.name / path.name
    stricter = []
    for where, names in _mappings(original):
        for name in names:
            for swap in (DELETE, None, "x", True, 0, -1, 1e9, [1.0, 2.0, 3.0], {}):
                document = copy.deepcopy(original)
                if swap is DELETE:
                    del _at(document, where)[name]
                else:
                    _at(document, where)[name] = swap
                loaded, valid = _verdicts(kind, target, document)
                if loaded and not valid:
                    stricter.append(f"{key_of([*where, name])} = {swap!r}")
    assert stricter == [], "\n".join(stricter)


PARAMS = (
    WorldParams,
    HuntCrossleyParams,
    MembraneParams,
    ToolParams,
    SensorParams,
    AxisParams,
    HandParams,
    AdmittanceParams,
    FilterParams,
    FeedbackParams,
    LimitParams,
    LateralParams,
    PassivityParams,
    SafetyParams,
    MasterDynamics,
    MappingParams,
)
# Bound edges a check across fields refuses with the other fields at their defaults: a tensile
# strength just above 0 is below the adhesion (it could never peel), an f_max just above 0 is
# below the default f_spring; a toe curvature just above 0 makes a toe of no span (b s_toe < 1e-6).
ACROSS = {(MembraneParams, "tensile_strength"), (MembraneParams, "toe_curvature"), (LimitParams, "f_max")}
BOUNDS = [
    (cls, field.name, field_bound(field))
    for cls in PARAMS
    for field in dataclasses.fields(cls)
    if field_bound(field) is not None
]


@pytest.mark.parametrize(("cls", "name", "bound"), BOUNDS, ids=[f"{c.__name__}.{n}" for c, n, _ in BOUNDS])
def test_a_declared_bound_is_the_one_the_constructor_checks(cls, name: str, bound) -> None:
    """Just past each declared limit the constructor refuses; at it (just inside when strict)
    it accepts, so the schema's range is the reader's."""
    edges = []
    if bound.low > -math.inf:
        step = 1 if bound.integer else max(abs(bound.low), 1.0) * 1e-9
        outside, inside = bound.low - step, (bound.low + step if bound.strict else bound.low)
        edges.append((outside, inside, (cls, name) not in ACROSS))
    if bound.high < math.inf:
        edges.append((bound.high * (1 + 1e-9) + 1e-12, bound.high, True))
    assert edges
    for outside, inside, check_inside in edges:
        with pytest.raises(ValueError):
            cls(**{name: int(outside) if bound.integer else outside})
        if check_inside:
            cls(**{name: int(inside) if bound.integer else inside})
