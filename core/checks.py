"""Constructor checks of parameter values, one implementation for every package: a number is a
finite real (never a bool) within its range, or the package's own error names the field, what
was expected and what it got."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any


def expected_number(low: float = -math.inf, high: float = math.inf, strict: bool = False) -> str:
    """What a check expects, in words: "a finite number > 0", "... >= 0 and <= 1"."""
    bounds = []
    if low > -math.inf:
        bounds.append(f"{'>' if strict else '>='} {low:g}")
    if high < math.inf:
        bounds.append(f"<= {high:g}")
    return " ".join(["a finite number", " and ".join(bounds)]).strip()


def check_number(
    value: object,
    what: str,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    strict: bool = False,
    error: type[Exception] = ValueError,
) -> float:
    """`value` as a float if it is a finite real number with low <= value <= high (low < value
    when `strict`); else `error("{what}: expected ..., got {value!r}")`."""
    number = not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)
    if number and (value > low or (value == low and not strict)) and value <= high:
        return float(value)
    raise error(f"{what}: expected {expected_number(low, high, strict)}, got {value!r}")


def check_integer(value: object, what: str, *, low: int = 0, error: type[Exception] = ValueError) -> int:
    """`value` if it is an integer (never a bool) >= low; else `error`."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise error(f"{what}: expected an integer >= {low}, got {value!r}")
    return value


def check_fields(
    params: object,
    section: str,
    names: tuple[str, ...],
    *,
    low: float = 0.0,
    high: float = math.inf,
    strict: bool = False,
    error: type[Exception] = ValueError,
) -> None:
    """`check_number` on each named field of `params`, reported as `section.name`."""
    for name in names:
        check_number(
            getattr(params, name), f"{section}.{name}", low=low, high=high, strict=strict, error=error
        )


@dataclass(frozen=True)
class Bound:
    """A parameter field's declared range and unit: the one statement both its constructor's
    check (`check_bounds`) and the config schema (`core.schema.params`) read. `integer`: an
    integer >= low (never a bool)."""

    low: float = -math.inf
    high: float = math.inf
    strict: bool = False
    unit: str = ""
    integer: bool = False


def bounded(
    default: object,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    strict: bool = False,
    unit: str = "",
    integer: bool = False,
) -> Any:
    """A dataclass field with `default` and its `Bound` (low < value when `strict`)."""
    bound = Bound(low, high, strict, unit, integer)
    return dataclasses.field(default=default, metadata={"bound": bound})


def field_bound(field: dataclasses.Field) -> Bound | None:
    return field.metadata.get("bound")


def check_bounds(
    params: object, section: str, names: tuple[str, ...] | None = None, *, error: type[Exception] = ValueError
) -> None:
    """`check_number` (or `check_integer`) on each bounded field of `params` (the `names` given,
    in their order; else all, in declaration order), reported as `section.name` (`name` when
    `section` is empty); a null value of a field whose default is null is left alone."""
    fields = {f.name: f for f in dataclasses.fields(params)}  # type: ignore[arg-type]
    for name in names if names is not None else tuple(fields):
        bound, value = field_bound(fields[name]), getattr(params, name)
        if bound is None or (value is None and fields[name].default is None):
            continue
        what = f"{section}.{name}" if section else name
        if bound.integer:
            check_integer(value, what, low=int(bound.low), error=error)
        else:
            check_number(value, what, low=bound.low, high=bound.high, strict=bound.strict, error=error)
