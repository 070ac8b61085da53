"""The seed's timeout counter (slides 103-104), counted in control cycles."""

from __future__ import annotations

from compliance.errors import FixtureError


def check_cycles(cycles: int | None) -> int | None:
    """Validate a timeout in cycles: None (never expires) or an int >= 0."""
    if cycles is None:
        return None
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 0:
        raise FixtureError(f"timeout: expected None or an integer number of cycles >= 0, got {cycles!r}")
    return cycles


class Timeout:
    """Remaining cycles before a fixture goes silent; None means it never expires.

    `tick()` implements the seed's `if (t > 0) then begin t = t - 1 ...`: it returns True (the
    fixture acts this cycle) and counts down, or False once the counter has reached zero. A fixture
    armed with t cycles therefore acts for exactly t evaluations.
    """

    __slots__ = ("remaining",)

    def __init__(self, cycles: int | None) -> None:
        self.remaining = check_cycles(cycles)

    def tick(self) -> bool:
        remaining = self.remaining
        if remaining is None:
            return True
        if remaining > 0:
            self.remaining = remaining - 1
            return True
        return False

    def tick_many(self, count: int) -> int:
        """Count `count` cycles at once; return how many of them the fixture acts in."""
        remaining = self.remaining
        if remaining is None:
            return count
        acting = min(remaining, count)
        self.remaining = remaining - acting
        return acting

    def refresh(self, cycles: int | None) -> None:
        self.remaining = check_cycles(cycles)
