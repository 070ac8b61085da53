"""A set of fixtures whose wrenches add up, each with its own timeout, enabled by name."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from compliance.base import Fixture, check_poses
from compliance.errors import FixtureError


class FixtureSet:
    """Sum of the world wrenches of the enabled fixtures.

    A disabled fixture is skipped entirely: its timeout does not count down. Name lookups are for
    set-up and user commands; the loop calls `evaluate` only.
    """

    def __init__(self, fixtures: Sequence[Fixture], enabled: Sequence[bool] | None = None) -> None:
        self.fixtures = tuple(fixtures)
        names = [fixture.name for fixture in self.fixtures]
        duplicates = sorted({name for name in names if names.count(name) > 1})
        if duplicates:
            raise FixtureError(f"fixture names must be unique, repeated: {duplicates}")
        self._index = {name: i for i, name in enumerate(names)}
        flags = [True] * len(self.fixtures) if enabled is None else [bool(e) for e in enabled]
        if len(flags) != len(self.fixtures):
            raise FixtureError(f"enabled: expected {len(self.fixtures)} flags, got {len(flags)}")
        self._enabled = flags
        self._active = self._active_fixtures()

    def __len__(self) -> int:
        return len(self.fixtures)

    def __iter__(self) -> Iterator[Fixture]:
        return iter(self.fixtures)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._index)

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise FixtureError(f"no fixture named {name!r}; the set has {list(self._index)}") from None

    def __getitem__(self, name: str) -> Fixture:
        return self.fixtures[self.index(name)]

    def is_enabled(self, name: str) -> bool:
        return self._enabled[self.index(name)]

    def enable(self, name: str) -> None:
        self._enabled[self.index(name)] = True
        self._active = self._active_fixtures()

    def disable(self, name: str) -> None:
        self._enabled[self.index(name)] = False
        self._active = self._active_fixtures()

    def _active_fixtures(self) -> tuple[Fixture, ...]:
        return tuple(f for f, on in zip(self.fixtures, self._enabled, strict=True) if on)

    def evaluate(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        velocity: np.ndarray,
        angular_velocity: np.ndarray,
    ) -> np.ndarray:
        """World wrench [f; tau] (N, N m) summed over the enabled fixtures; one timeout cycle each."""
        total = np.zeros(6)
        for fixture in self._active:
            total += fixture.evaluate(position, rotation, velocity, angular_velocity)
        return total

    def evaluate_many(
        self,
        positions: np.ndarray,
        rotations: np.ndarray,
        velocities: np.ndarray,
        angular_velocities: np.ndarray,
        *,
        count_timeout: bool = True,
    ) -> np.ndarray:
        """(N, 6) sums; with `count_timeout` equal to N consecutive `evaluate` calls."""
        total = np.zeros((check_poses(positions, rotations, velocities, angular_velocities), 6))
        for fixture in self._active:
            total += fixture.evaluate_many(
                positions, rotations, velocities, angular_velocities, count_timeout=count_timeout
            )
        return total
