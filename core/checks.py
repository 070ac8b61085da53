"""Constructor checks of parameter values, one implementation for every package: a number is a
finite real (never a bool) within its range, or the package's own error names the field, what
was expected and what it got."""

from __future__ import annotations

import math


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
