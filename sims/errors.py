"""Exceptions of the sims package (a leaf: its own classes, the project's message format)."""

import math

from core.config import ConfigError


class SimError(ValueError):
    """Simulation parameters that break a model's definition."""


# A malformed `sim:` section: the project's one config error, under this package's name.
SimConfigError = ConfigError


def check_fields(
    params: object,
    section: str,
    names: tuple[str, ...],
    *,
    low: float = 0.0,
    strict: bool = False,
    high: float = math.inf,
) -> None:
    """Raise SimError unless every named field of `params` is a finite number in range
    (low < value when `strict`, else low <= value; value <= high)."""
    for name in names:
        value = getattr(params, name)
        number = not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)
        if not number or value < low or (strict and value == low) or value > high:
            bound = f"> {low:g}" if strict else f">= {low:g}"
            expected = f"a number {bound}" + (f" and <= {high:g}" if high < math.inf else "")
            raise SimError(f"{section}.{name}: expected {expected}, got {value!r}")
