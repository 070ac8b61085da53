"""Validation shared by the frozen parameter dataclasses."""

from __future__ import annotations

import math

from scaling.errors import ScalingError


def check_number(value: float, what: str, *, minimum: float | None = None, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScalingError(f"{what}: expected a finite number, got {value!r}")
    if positive and value <= 0:
        raise ScalingError(f"{what}: expected a number > 0, got {value!r}")
    if minimum is not None and value < minimum:
        raise ScalingError(f"{what}: expected a number >= {minimum:g}, got {value!r}")
    return float(value)
