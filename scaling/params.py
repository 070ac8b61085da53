"""Validation shared by the frozen parameter dataclasses: `core.checks` with this package's error."""

from __future__ import annotations

import math

from core import checks
from scaling.errors import ScalingError


def check_number(value: float, what: str, *, minimum: float | None = None, positive: bool = False) -> float:
    """A finite number (> 0 when `positive`, >= `minimum` when given), or ScalingError."""
    low = 0.0 if positive else (-math.inf if minimum is None else minimum)
    return checks.check_number(value, what, low=low, strict=positive, error=ScalingError)
