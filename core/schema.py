"""JSON Schema (draft 2020-12) fragments of what `core.config.Reader` accepts, one per reader
method, so that a config section's schema is written with the same words as its reader
(`number(positive=True, unit="m")` beside `reader.number(..., positive=True, unit="m")`), and
the schema of a parameter dataclass is generated from its fields and their declared `Bound`s
(`core.checks.bounded`), the statement its constructor checks.

What a schema cannot say, it leaves looser than the reader, never stricter: a file the loader
accepts always validates. Looser: numbers are not checked finite (JSON has no inf or NaN; YAML
has), `integer` admits 1.0, and checks across keys (an end after its start, a name used once, a
tensile strength above the adhesion, a speed the joints reach) are only described.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Mapping, Sequence
from typing import Any

from core.checks import Bound, field_bound

DRAFT = "https://json-schema.org/draft/2020-12/schema"
Schema = dict[str, Any]


def _noted(schema: Schema, unit: str = "", note: str = "") -> Schema:
    """`schema` with a description: the note, then the unit in parentheses."""
    text = " ".join(part for part in (note, f"({unit})" if unit else "") if part)
    return {**schema, "description": text} if text else schema


def number(
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    positive: bool = False,
    unit: str = "",
    note: str = "",
) -> Schema:
    """`Reader.number`: a finite number, > 0 when `positive`, within [minimum, maximum]."""
    schema: Schema = {"type": "number"}
    if positive:
        schema["exclusiveMinimum"] = 0
    if minimum is not None:
        schema["minimum"] = minimum
    if maximum is not None:
        schema["maximum"] = maximum
    return _noted(schema, unit, note)


def bound(value: Bound, note: str = "") -> Schema:
    """A number (or integer) within a declared `Bound`."""
    schema: Schema = {"type": "integer" if value.integer else "number"}
    if value.low > -math.inf:
        schema["exclusiveMinimum" if value.strict else "minimum"] = value.low
    if value.high < math.inf:
        schema["maximum"] = value.high
    return _noted(schema, value.unit, note)


def integer(*, minimum: int | None = None, note: str = "") -> Schema:
    """`Reader.integer`."""
    schema: Schema = {"type": "integer"}
    if minimum is not None:
        schema["minimum"] = minimum
    return _noted(schema, note=note)


def boolean(note: str = "") -> Schema:
    return _noted({"type": "boolean"}, note=note)


def string(note: str = "") -> Schema:
    """`Reader.string`: a non-empty string."""
    return _noted({"type": "string", "minLength": 1}, note=note)


def strings(note: str = "") -> Schema:
    """`Reader.strings`: a list of non-empty strings."""
    return _noted({"type": "array", "items": string()}, note=note)


def enum(choices: Sequence[str], note: str = "") -> Schema:
    return _noted({"enum": list(choices)}, note=note)


def path(note: str = "") -> Schema:
    """`Reader.path`: an existing file, relative to the config's folder (not checked here)."""
    return string(" ".join(("A file, relative to this file's folder.", note)).strip())


def seconds(*, positive: bool = False, note: str = "") -> Schema:
    """`Reader.seconds`: a time >= 0 (> 0 when `positive`)."""
    schema: Schema = {"type": "number", ("exclusiveMinimum" if positive else "minimum"): 0}
    return _noted(schema, "s", note)


def interval(note: str = "") -> Schema:
    """`Reader.interval`: [start, end], 0 <= start < end."""
    return _noted(
        {"type": "array", "prefixItems": [seconds(), seconds()], "items": False, "minItems": 2},
        "s",
        " ".join(("[start, end], the end after the start.", note)).strip(),
    )


def cycles(note: str = "") -> Schema:
    """`Reader.cycles`: seconds >= 0 making a whole number of a loop's cycles, or null (never)."""
    text = " ".join((note, "A whole number of the loop's cycles; null: never.")).strip()
    return _noted({"type": ["number", "null"], "minimum": 0}, "s", text)


def vector(size: int = 3, *, unit: str = "", minimum: float | None = None, note: str = "") -> Schema:
    """`Reader.vector` (`nonnegative` with minimum=0): `size` numbers."""
    items: Schema = {"type": "number"} if minimum is None else {"type": "number", "minimum": minimum}
    return _noted({"type": "array", "items": items, "minItems": size, "maxItems": size}, unit, note)


def direction(note: str = "", *, size: int = 3) -> Schema:
    """`Reader.direction`: `size` numbers, not all zero (not normalised)."""
    return vector(size, note=" ".join(("A non-zero direction (normalised when read).", note)).strip())


def points(*, unit: str = "m", min_items: int = 1, note: str = "") -> Schema:
    """`Reader.points`: a non-empty list of [x, y, z] rows."""
    schema = {"type": "array", "items": vector(3), "minItems": min_items}
    return _noted(schema, unit, note)


def matrix(size: int, *, unit: str = "", note: str = "") -> Schema:
    """`Reader.matrix`: a size x size matrix (a list of rows), or `size` numbers, its diagonal."""
    rows = {"type": "array", "items": vector(size), "minItems": size, "maxItems": size}
    return _noted({"anyOf": [vector(size), rows]}, unit, note)


def one_key(forms: Mapping[str, Schema], note: str = "") -> Schema:
    """`Reader.one_of`: a mapping with exactly one of the `forms` as its key."""
    options = [mapping({name: schema}, (name,)) for name, schema in forms.items()]
    return _noted({"oneOf": options}, note=note)


def rotation() -> Schema:
    """`Reader.rotation`."""
    return one_key(
        {
            "rpy": vector(3, unit="rad", note="Roll, pitch, yaw (URDF: Rz(y) Ry(p) Rx(r))."),
            "quaternion_xyzw": vector(4, note="A unit quaternion (norm 1 within 1e-6)."),
            "matrix": matrix(3, note="Orthonormal, determinant +1 (within 1e-6)."),
        },
        "A rotation; default: the identity.",
    )


def frame(note: str = "") -> Schema:
    """`Reader.frame`: {translation, rotation}, the identity by default."""
    return mapping({"translation": vector(3, unit="m"), "rotation": rotation()}, note=note)


def nullable(schema: Schema) -> Schema:
    """`schema`, or null (which the reader takes for its default)."""
    return {"anyOf": [schema, {"type": "null"}], **_description(schema)}


def _description(schema: Schema) -> Schema:
    return {"description": schema["description"]} if "description" in schema else {}


def mapping(
    properties: Mapping[str, Schema], required: Sequence[str] = (), *, note: str = "", null: bool = False
) -> Schema:
    """`Reader.mapping`: exactly these keys (`required` present); `null`: null reads as {}."""
    schema: Schema = {"type": ["object", "null"] if null else "object", "properties": dict(properties)}
    if required:
        schema["required"] = list(required)
    schema["additionalProperties"] = False
    return _noted(schema, note=note)


def params(cls: type, *, defaults: Mapping[str, object] | None = None, note: str = "") -> Schema:
    """The schema of a parameter dataclass as `Reader.params` reads it (null: the defaults):
    each field typed by its default (boolean, integer, n numbers, string, number; a null
    default admits null or a number), ranged and united by its declared `Bound`."""
    defaults = dict(defaults or {})
    properties = {}
    for field in dataclasses.fields(cls):
        default = defaults.get(field.name, field.default)
        properties[field.name] = {**_field(default, field_bound(field) or Bound()), "default": default}
    text = " ".join(part for part in (_doc(cls), note) if part)
    return mapping(properties, note=text, null=True)


def _field(default: object, declared: Bound) -> Schema:
    """`Reader._field`'s typing of a value by its field's default."""
    if isinstance(default, bool):
        return boolean()
    if isinstance(default, int):
        return {**bound(declared), "type": "integer"}
    if isinstance(default, tuple):
        return vector(len(default), unit=declared.unit)
    if isinstance(default, str):
        return string()
    schema = bound(declared)
    if default is None:
        schema["type"] = [schema["type"], "null"]
    return schema


def _doc(cls: type) -> str:
    """The class's own docstring on one line (not the one dataclass writes for it)."""
    doc = cls.__doc__ or ""
    return "" if doc.startswith(f"{cls.__name__}(") else " ".join(inspect.cleandoc(doc).split())


__all__ = [
    "DRAFT",
    "Schema",
    "boolean",
    "bound",
    "cycles",
    "direction",
    "enum",
    "frame",
    "integer",
    "interval",
    "mapping",
    "matrix",
    "nullable",
    "number",
    "one_key",
    "params",
    "path",
    "points",
    "rotation",
    "seconds",
    "string",
    "strings",
    "vector",
]
