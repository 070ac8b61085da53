"""Exceptions of the sims package (a leaf: its own classes, the project's message format)."""

import math

from core import checks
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
    """`core.checks.check_fields` raising SimError: every named field of `params` a finite
    number in range (low < value when `strict`, else low <= value; value <= high)."""
    checks.check_fields(params, section, names, low=low, high=high, strict=strict, error=SimError)
