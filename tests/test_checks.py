"""core.checks: what a number check accepts, and what its message says."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from core.checks import check_integer, check_number
from scaling import ScalingError
from scaling.params import check_number as scaling_check
from sims.errors import SimError, check_fields


@given(st.floats(allow_nan=True, allow_infinity=True), st.floats(-10, 10), st.floats(-10, 10), st.booleans())
def test_accepts_exactly_the_finite_numbers_in_range(value, low, high, strict) -> None:
    inside = math.isfinite(value) and (value > low or (value == low and not strict)) and value <= high
    try:
        assert check_number(value, "x", low=low, high=high, strict=strict) == value
        accepted = True
    except ValueError:
        accepted = False
    assert accepted == inside


def test_messages_and_error_types() -> None:
    with pytest.raises(ValueError, match=r"^safety\.share: expected a finite number > 0 and <= 1, got 0$"):
        check_number(0, "safety.share", low=0.0, high=1.0, strict=True)
    with pytest.raises(ValueError, match="expected a finite number, got True"):
        check_number(True, "gain")  # a bool is not a number, whatever Python says
    with pytest.raises(ValueError, match=r"expected an integer >= 1, got 2\.0"):
        check_integer(2.0, "cycles", low=1)
    with pytest.raises(ScalingError, match="alpha: expected a finite number > 0, got -1"):
        scaling_check(-1, "alpha", positive=True)
    with pytest.raises(SimError, match=r"tissue\.depth: expected a finite number >= 0, got nan"):
        check_fields(type("P", (), {"depth": math.nan})(), "tissue", ("depth",))
