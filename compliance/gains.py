"""Signed per-axis gains of a compliance fixture (seed slides 103-104)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from compliance.errors import FixtureError


def as_vector3(value: object, what: str) -> np.ndarray:
    """Return `value` as a read-only finite float (3,) array, or raise FixtureError."""
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise FixtureError(f"{what}: expected 3 numbers, got {value!r}") from exc
    if array.shape != (3,):
        raise FixtureError(f"{what}: expected 3 numbers, got {value!r}")
    if not np.all(np.isfinite(array)):
        raise FixtureError(f"{what}: expected finite numbers, got {value!r}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class SignedGains:
    """A per-axis gain with one value for q_i <= 0 (`negative`) and one for q_i > 0 (`positive`).

    Signs follow the seed (slide 104): the term added to the master force is `gain * q_i`, so a
    restoring spring or a dissipating damper has a NEGATIVE gain.
    """

    negative: np.ndarray
    positive: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "negative", as_vector3(self.negative, "negative"))
        object.__setattr__(self, "positive", as_vector3(self.positive, "positive"))

    @classmethod
    def zero(cls) -> SignedGains:
        return cls(np.zeros(3), np.zeros(3))

    @classmethod
    def symmetric(cls, values: object) -> SignedGains:
        """The same gain on both sides of every axis."""
        return cls(values, values)  # type: ignore[arg-type]

    def is_zero(self) -> bool:
        return not (np.any(self.negative) or np.any(self.positive))

    def max(self) -> float:
        return float(max(self.negative.max(), self.positive.max()))
