"""Config files: YAML read safely, one error type, one typed reader with key paths, kinds.

Every error names the file, the key path (``fixtures[2].stiffness.negative``), the value found
(cut to a short prefix: a value is never expanded in full, so a YAML alias bomb stays small) and
what was expected, so that the user can fix the file without reading our code. Unknown keys are
errors, so a typo never silently falls back to a default. SI units throughout.

The YAML reader refuses what would otherwise crash or hang further in: files that are not UTF-8
text, files larger than `MAX_FILE_BYTES`, nesting deeper than libyaml's limit, numbers longer
than `MAX_NUMBER_CHARS` characters, and keys given twice in one mapping.
"""

from __future__ import annotations

import dataclasses
import math
import re
import reprlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml

from core import schema
from core.schema import Schema

MAX_FILE_BYTES = 4 * 1024 * 1024  # a config is a few kB; a mesh lives in its own file
MAX_NUMBER_CHARS = 100  # no SI quantity needs more digits; int() of 5,000 digits fails
_SHOWN = 80  # characters of a value a message shows
_KEY_SHOWN = 200  # characters of a key path a message shows

_short = reprlib.Repr()
_short.maxlevel, _short.maxlist, _short.maxtuple, _short.maxdict = 3, 4, 4, 4
_short.maxstring, _short.maxother, _short.maxlong = _SHOWN, _SHOWN, _SHOWN


def shown(value: object) -> str:
    """`repr(value)` cut to a short prefix, built without expanding nested or shared values."""
    try:
        text = _short.repr(value)
    except ValueError:  # an int too long for repr (Python's digit limit)
        text = f"<an integer of {value.bit_length()} bits>" if isinstance(value, int) else "<a value>"
    return text if len(text) <= _SHOWN else text[: _SHOWN - 3] + "..."


class ConfigError(ValueError):
    """A config file is malformed: `file: key: got value, expected ...`.

    `reveal=False` withholds the value: the file lies outside the folder of the config that
    referenced it, and its contents are none of the message's business."""

    def __init__(self, file: str, key: str, value: object, expected: str, *, reveal: bool = True) -> None:
        # The key and the expectation may quote the file (a key, a path it names): one line.
        self.file, self.value, self.expected = str(file), value, _printable(expected)
        key = _printable(key) or "<top level>"
        self.key = key if len(key) <= _KEY_SHOWN else key[: _KEY_SHOWN - 3] + "..."
        got = shown(value) if reveal else "a value not shown (the file is outside the config's folder)"
        super().__init__(f"{self.file}: {self.key}: got {got}, expected {self.expected}")


def _printable(text: str) -> str:
    """`text` with its unprintable characters escaped: a key or a path from the file holding a
    line break or a control character must not break the message's one line."""
    return text if text.isprintable() else "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class _Loader(yaml.CSafeLoader if yaml.__with_libyaml__ else yaml.SafeLoader):  # type: ignore[misc]
    """The safe loader (libyaml's: its nesting limit stops deep documents before Python's
    recursion does), refusing duplicate keys and over-long numbers. YAML 1.1 reads `1e-3` as a
    string; engineers write it, so it is read as a float."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        first_line: dict[object, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = first_line.get(key)
            except TypeError:  # an unhashable key: the base class reports it
                continue
            if first is not None:
                raise _Refused(key, f"a key given once per mapping (first at line {first})", key_node)
            first_line[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep)


class _Refused(yaml.constructor.ConstructorError):
    """Well-formed YAML the reader refuses: the value found and what was expected."""

    def __init__(self, value: object, expected: str, node: yaml.Node) -> None:
        super().__init__(None, None, expected, node.start_mark)
        self.value, self.expected = value, expected


def _bounded(construct: Callable[[Any, yaml.ScalarNode], Any]) -> Callable[[Any, yaml.ScalarNode], Any]:
    def bounded(loader: Any, node: yaml.ScalarNode) -> Any:
        if len(node.value) > MAX_NUMBER_CHARS:
            raise _Refused(
                _Problem(f"a number of {len(node.value)} characters"),
                f"a number of at most {MAX_NUMBER_CHARS} characters",
                node,
            )
        return construct(loader, node)

    return bounded


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(\d+(\.\d*)?|\.\d+)[eE][-+]?\d+$"),
    list("-+0123456789."),
)
_Loader.add_constructor("tag:yaml.org,2002:int", _bounded(yaml.SafeLoader.construct_yaml_int))
_Loader.add_constructor("tag:yaml.org,2002:float", _bounded(yaml.SafeLoader.construct_yaml_float))


def read_yaml(path: str | Path, *, reveal: bool = True) -> Any:
    """Parse a YAML file; an unreadable, oversized, non-UTF-8 or malformed file raises
    ConfigError naming the file and the line (`reveal=False`: and none of its contents)."""
    path = Path(path)
    file = str(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ConfigError(file, "<file>", f"{size} bytes", f"a config of at most {MAX_FILE_BYTES} bytes")
        data = path.read_bytes()
    except OSError as exc:
        raise ConfigError(file, "<file>", file, f"a readable file ({exc.strerror})") from exc
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        where = f"byte 0x{data[exc.start]:02x} at offset {exc.start}"
        raise ConfigError(file, "<file>", where, "UTF-8 text (a YAML config)") from None
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "<document>"
        if isinstance(exc, _Refused):
            raise ConfigError(file, where, exc.value, exc.expected, reveal=reveal) from None
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(file, where, _Problem(problem), "valid YAML") from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise ConfigError(file, "<document>", _Problem(type(exc).__name__), "valid YAML") from None


class _Problem(str):
    """A parser's words, shown as they are (not quoted like a value from the file)."""

    def __repr__(self) -> str:
        return str(self)


TICK_S = 0.001  # s: one session tick, 1 ms of simulated time (the 1 kHz tick of `Rates`)


@dataclass(frozen=True)
class Rates:
    """The loop rates of a session (Hz): the tick (the session's step, 1 kHz), the physics
    (a whole multiple of the tick), the master loop and the controller (whole divisors). A
    parser that turns seconds into cycles takes these, so a time lasts as long at every rate."""

    tick_hz: float = 1000.0
    physics_hz: float = 1000.0
    master_loop_hz: float = 1000.0
    controller_hz: float = 1000.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value < math.inf:
                raise ValueError(f"rates.{field.name}: expected a finite rate > 0 (Hz), got {value!r}")

    @property
    def tick_s(self) -> float:
        return 1.0 / self.tick_hz


DEFAULT_RATES = Rates()  # everything at the 1 kHz tick


class Reader:
    """Typed access to a parsed YAML tree of `file`; every failure becomes a ConfigError with the
    key path. Relative paths are read from the file's folder. `reveal=False` keeps values out
    of the messages (a file outside the referencing config's folder)."""

    def __init__(self, file: str | Path, *, reveal: bool = True) -> None:
        self.file = str(file)
        self.directory = Path(file).parent
        self.reveal = reveal

    def fail(self, key: str, value: object, expected: str) -> ConfigError:
        return ConfigError(self.file, key, value, expected, reveal=self.reveal)

    # -- structure -----------------------------------------------------------------------------
    def mapping(
        self,
        value: object,
        key: str,
        required: Sequence[str] = (),
        optional: Sequence[str] = (),
        *,
        none_is_empty: bool = False,
    ) -> dict[str, Any]:
        """A mapping with exactly the allowed keys (`required` present); null reads as {} when
        `none_is_empty`."""
        if value is None and none_is_empty:
            value = {}
        if not isinstance(value, dict):
            raise self.fail(key, value, "a mapping")
        allowed = (*required, *optional)
        for name in value:
            if name not in allowed:
                where = _join(key, name if self.reveal else "<a key not shown>")
                raise self.fail(where, name, f"one of the keys: {', '.join(allowed)}")
        for name in required:
            if name not in value:
                raise self.fail(_join(key, name), None, "a value (this key is required)")
        return value

    def one_of(self, value: object, key: str, forms: Sequence[str]) -> tuple[str, object]:
        """A mapping with exactly one of `forms` as its key: (the form, its value)."""
        table = self.mapping(value, key, (), forms)
        if len(table) != 1:
            raise self.fail(key, value, f"exactly one of {', '.join(forms)}")
        ((form, data),) = table.items()
        return form, data

    def sequence(self, value: object, key: str, what: str, *, empty: bool = True) -> list:
        if not isinstance(value, list) or (not empty and not value):
            raise self.fail(key, value, f"a {'' if empty else 'non-empty '}list of {what}")
        return value

    # -- scalars -------------------------------------------------------------------------------
    def number(
        self,
        value: object,
        key: str,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        positive: bool = False,
        unit: str = "",
    ) -> float:
        """A finite number (not a boolean), > 0 when `positive`, within [minimum, maximum]."""
        suffix = f" ({unit})" if unit else ""
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.fail(key, value, f"a finite number{suffix}")
        if positive and value <= 0:
            raise self.fail(key, value, f"a number > 0{suffix}")
        if minimum is not None and value < minimum:
            raise self.fail(key, value, f"a number >= {minimum:g}{suffix}")
        if maximum is not None and value > maximum:
            raise self.fail(key, value, f"a number <= {maximum:g}{suffix}")
        return float(value)

    def integer(self, value: object, key: str, *, minimum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or (minimum is not None and value < minimum):
            raise self.fail(key, value, "an integer" if minimum is None else f"an integer >= {minimum}")
        return value

    def boolean(self, value: object, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, value, "true or false")
        return value

    def string(self, value: object, key: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(key, value, "a non-empty string")
        return value

    def strings(self, value: object, key: str) -> tuple[str, ...]:
        """A list of non-empty strings (a bare string is refused, not read letter by letter)."""
        if not isinstance(value, list):
            raise self.fail(key, value, "a list of names")
        return tuple(self.string(item, f"{key}[{i}]") for i, item in enumerate(value))

    def enum(self, value: object, key: str, choices: Sequence[str]) -> str:
        if not isinstance(value, str) or value not in choices:
            raise self.fail(key, value, f"one of {', '.join(choices)}")
        return value

    def seconds(self, value: object, key: str, *, positive: bool = False) -> float:
        """A finite duration or time (s), >= 0 (> 0 when `positive`)."""
        if isinstance(value, bool) or not isinstance(value, int | float) or not 0 <= value < math.inf:
            raise self.fail(key, value, "finite seconds >= 0")
        if positive and value <= 0:
            raise self.fail(key, value, "finite seconds > 0")
        return float(value)

    def interval(self, value: object, key: str) -> tuple[float, float]:
        """[start, end] in seconds, finite, 0 <= start < end."""
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(key, value, "[start, end] in seconds")
        start, end = (self.seconds(v, f"{key}[{i}]") for i, v in enumerate(value))
        if end <= start:
            raise self.fail(f"{key}[1]", value[1], f"an end after the start ({start:g} s)")
        return start, end

    def cycles(self, value: object, key: str, rate_hz: float) -> int | None:
        """Seconds (or null: never) to whole cycles of a loop at `rate_hz`; a fraction of a
        cycle is an error."""
        if value is None:
            return None
        seconds = self.number(value, key, minimum=0.0)
        cycles = seconds * rate_hz
        if abs(cycles - round(cycles)) > 1e-6:
            below, above = math.floor(cycles) / rate_hz, math.ceil(cycles) / rate_hz
            raise self.fail(
                key,
                value,
                f"a whole number of cycles at {rate_hz:g} Hz ({cycles:g} cycles; {below:g} s and"
                f" {above:g} s are whole)",
            )
        return round(cycles)

    # -- arrays --------------------------------------------------------------------------------
    def vector(self, value: object, key: str, size: int = 3, *, unit: str = "") -> np.ndarray:
        """`size` finite numbers."""
        if not isinstance(value, list) or len(value) != size:
            suffix = f" ({unit})" if unit else ""
            raise self.fail(key, value, f"a list of {size} numbers{suffix}")
        return np.array([self.number(item, f"{key}[{i}]") for i, item in enumerate(value)])

    def direction(self, value: object, key: str, size: int = 3) -> np.ndarray:
        """`size` finite numbers, not all zero (not normalised)."""
        vector = self.vector(value, key, size)
        # Its users normalise it by np.linalg.norm, whose square overflows to inf above ~1e154
        # (the direction would become zeros): refused, as a zero direction is.
        with np.errstate(over="ignore"):
            length = float(np.sqrt(vector @ vector))
        if not 1e-12 <= length < math.inf:
            raise self.fail(key, value, "a non-zero direction of finite length (|v|^2 below 1e308)")
        return vector

    def nonnegative(self, value: object, key: str, size: int = 3) -> np.ndarray:
        vector = self.vector(value, key, size)
        if np.any(vector < 0):
            raise self.fail(key, value, f"{size} numbers >= 0")
        return vector

    def points(self, value: object, key: str, count: int | None = None) -> np.ndarray:
        """A non-empty list of [x, y, z] rows (`count` of them when given)."""
        if not isinstance(value, list) or not value or (count is not None and len(value) != count):
            expected = "a list of [x, y, z] points" if count is None else f"{count} [x, y, z] rows"
            raise self.fail(key, value, expected)
        return np.array([self.vector(row, f"{key}[{i}]") for i, row in enumerate(value)]).reshape(-1, 3)

    def matrix(self, value: object, key: str, size: int) -> np.ndarray:
        """A size x size matrix, or `size` numbers meaning its diagonal."""
        if isinstance(value, list) and len(value) == size and all(not isinstance(v, list) for v in value):
            return np.diag(self.vector(value, key, size))
        if not isinstance(value, list) or len(value) != size:
            raise self.fail(key, value, f"a {size}x{size} matrix (list of rows) or {size} diagonal numbers")
        return np.array([self.vector(row, f"{key}[{i}]", size) for i, row in enumerate(value)])

    def rotation(self, value: object, key: str) -> np.ndarray:
        """{rpy: [r, p, y]} (URDF: Rz(y) Ry(p) Rx(r)), {quaternion_xyzw: [...]} or {matrix: ...}."""
        form, data = self.one_of(value, key, ("rpy", "quaternion_xyzw", "matrix"))
        where = f"{key}.{form}"
        if form == "rpy":
            return pin.rpy.rpyToMatrix(self.vector(data, where))
        if form == "quaternion_xyzw":
            x, y, z, w = self.vector(data, where, 4)
            if abs(math.hypot(x, y, z, w) - 1.0) > 1e-6:  # hypot: no overflow at 1e300
                raise self.fail(where, data, "a unit quaternion (norm 1 within 1e-6)")
            return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
        rotation = self.matrix(data, where, 3)
        if np.max(np.abs(rotation.T @ rotation - np.eye(3))) > 1e-6 or np.linalg.det(rotation) < 0:
            raise self.fail(where, data, "an orthonormal matrix with determinant +1 (within 1e-6)")
        return rotation

    def frame(self, value: object, key: str) -> tuple[np.ndarray, np.ndarray]:
        """{translation: [x, y, z], rotation: {...}}: (rotation, translation), identity by default."""
        table = self.mapping(value, key, (), ("translation", "rotation"))
        translation = self.vector(table.get("translation", [0.0, 0.0, 0.0]), f"{key}.translation")
        rotation = self.rotation(table.get("rotation", {"rpy": [0.0, 0.0, 0.0]}), f"{key}.rotation")
        return rotation, translation

    # -- files ---------------------------------------------------------------------------------
    def path(self, value: object, key: str) -> Path:
        """An existing file, relative to this file's folder."""
        path = self.directory / self.string(value, key)
        if not path.is_file():
            raise self.fail(key, value, f"an existing file (looked for {path})")
        return path

    def inside(self, path: Path) -> bool:
        """Whether `path` lies in this file's folder (or below it)."""
        return path.resolve().is_relative_to(self.directory.resolve())

    # -- parameter dataclasses -----------------------------------------------------------------
    def params(self, cls: type, data: object, key: str, overrides: dict[str, Any] | None = None) -> Any:
        """A frozen parameter dataclass from a mapping (null: the defaults): keys checked,
        values typed by the fields' defaults (booleans, integers, tuples of numbers, numbers;
        null where the default is null); the constructor's own check (a ValueError
        `[section.]field: expected ..., got ...`) is reported at the field's key."""
        table = self.mapping(data, key, (), [f.name for f in dataclasses.fields(cls)], none_is_empty=True)
        defaults = {f.name: f.default for f in dataclasses.fields(cls)}
        values: dict[str, Any] = dict(overrides or {})
        for name, value in table.items():
            values[name] = self._field(value, _join(key, name), defaults[name])
        try:
            return cls(**values)
        except ValueError as exc:
            head, _, rest = str(exc).partition(": ")
            field = head.rsplit(".", 1)[-1]
            expected = rest.removeprefix("expected ").rsplit(", got ", 1)[0]
            if field not in values:
                raise self.fail(key, table, str(exc)) from exc
            raise self.fail(_join(key, field), values.get(field), expected) from exc

    def _field(self, value: object, key: str, default: object) -> object:
        if isinstance(default, bool):
            return self.boolean(value, key)
        if default is None and value is None:
            return None  # an optional value left to its default
        if isinstance(default, int) and not isinstance(default, bool):
            return self.integer(value, key)
        if isinstance(default, tuple):
            return tuple(float(v) for v in self.vector(value, key, len(default)))
        if isinstance(default, str):
            return self.string(value, key)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.fail(key, value, "a finite number")
        return value  # as written: an int stays an int, as the dataclass would receive it


def _join(key: str, name: object) -> str:
    return f"{key}.{name}" if key else str(name)


@dataclass(frozen=True)
class Kind:
    """One entry of a `Kinds` registry: `build(reader, table, key, *context)`, the keys the
    kind requires and allows beyond the registry's common ones, and the JSON Schema of each of
    those keys (`core.schema`; see `Kinds.schema`)."""

    build: Callable[..., Any]
    required: tuple[str, ...] = ()
    optional: tuple[str, ...] = ()
    fields: Mapping[str, Schema] = dataclasses.field(default_factory=dict)
    also: Mapping[str, Any] = dataclasses.field(default_factory=dict)  # checks across the keys


class Kinds:
    """A registry `kind:` -> constructor, for lists of things that differ by kind (fixtures,
    constraints, tissues, phantoms, operator script segments).

    `read` dispatches on the entry's `kind:` key; `read_keyed` on which of the kinds' names is a
    key of the entry (`{hold: 1.0}`), its value being the kind's main argument. The keys of each
    kind are checked before its constructor runs. `fields` (the registry's, for its common keys,
    and each kind's) declare each key's schema: a kind's optional keys, when not given, are its
    fields that are not required, so the keys are written once for the reader and the schema."""

    def __init__(
        self,
        what: str,
        required: tuple[str, ...] = ("kind",),
        optional: tuple[str, ...] = (),
        fields: Mapping[str, Schema] | None = None,
    ):
        self.what, self.required, self.optional = what, required, optional
        self.fields: Mapping[str, Schema] = dict(fields or {})
        self.kinds: dict[str, Kind] = {}

    def __contains__(self, name: object) -> bool:
        return name in self.kinds

    def __iter__(self):
        return iter(self.kinds)

    def add(
        self, name: str, build: Callable[..., Any], required=(), optional=(), fields=None, also=None
    ) -> None:
        """`also`: schema the kind's entries meet besides their keys' (a check across keys)."""
        fields = dict(fields or {})
        if not optional:
            optional = tuple(f for f in fields if f not in required and f != name)
        self.kinds[name] = Kind(build, tuple(required), tuple(optional), fields, dict(also or {}))

    def register(self, name: str, required=(), optional=(), fields=None) -> Callable[[Callable], Callable]:
        """Decorator form of `add`."""

        def decorate(build: Callable) -> Callable:
            self.add(name, build, required, optional, fields)
            return build

        return decorate

    def schema(self, *, keyed: bool = False) -> Schema:
        """The JSON Schema of an entry: `oneOf` the kinds, each told by `kind: {const: name}`
        (`keyed`: by its name as the entry's key, as `read_keyed` reads it). A key without a
        declared schema is an error here (a test builds every schema), not a silent gap."""
        options = []
        for name, kind in self.kinds.items():
            common = () if keyed else (*self.required, *self.optional)  # read_keyed has none
            keys = (*([name] if keyed else []), *common, *kind.required, *kind.optional)
            declared = {**self.fields, **kind.fields}
            if not keyed:
                declared["kind"] = {"const": name}
            mismatch = sorted(set(keys) ^ set(declared))  # a key without a schema, or the reverse
            if mismatch:
                raise ValueError(f"{self.what} {name}: the keys and their schemas differ at {mismatch}")
            required = (name, *kind.required) if keyed else (*self.required, *kind.required)
            options.append({**schema.mapping({k: declared[k] for k in keys}, required), **kind.also})
        return {"oneOf": options}

    def read(self, reader: Reader, entry: object, key: str, *context: Any) -> Any:
        """The entry built by its kind's constructor, `build(reader, table, key, *context)`."""
        spec, table = self.table(reader, entry, key)
        return spec.build(reader, table, key, *context)

    def table(self, reader: Reader, entry: object, key: str) -> tuple[Kind, dict[str, Any]]:
        """The entry's kind and its keys, checked (for callers that read common keys first)."""
        if not isinstance(entry, dict):
            raise reader.fail(key, entry, f"a mapping with {', '.join(self.required)}")
        kind = entry.get("kind")
        if not isinstance(kind, str) or kind not in self.kinds:
            raise reader.fail(f"{key}.kind", kind, f"one of {', '.join(self.kinds)}")
        spec = self.kinds[kind]
        table = reader.mapping(entry, key, (*self.required, *spec.required), (*self.optional, *spec.optional))
        return spec, table

    def read_keyed(self, reader: Reader, entry: object, key: str, *context: Any) -> Any:
        if not isinstance(entry, dict):
            raise reader.fail(key, entry, f"a mapping like {{{next(iter(self.kinds))}: ...}}")
        names = [name for name in self.kinds if name in entry]
        if len(names) != 1:
            raise reader.fail(key, entry, f"exactly one of {', '.join(self.kinds)}")
        (kind,) = names
        spec = self.kinds[kind]
        for name in entry:
            if name != kind and name not in spec.required and name not in spec.optional:
                allowed = ", ".join((*spec.required, *spec.optional)) or "-"
                raise reader.fail(f"{key}.{name}", name, f"one of: {kind}, {allowed}")
        return spec.build(reader, entry, key, kind, *context)


__all__ = [
    "DEFAULT_RATES",
    "MAX_FILE_BYTES",
    "MAX_NUMBER_CHARS",
    "TICK_S",
    "ConfigError",
    "Kind",
    "Kinds",
    "Rates",
    "Reader",
    "read_yaml",
]
