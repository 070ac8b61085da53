"""What every fixture shares: a name, the seed's timeout, single and vectorised evaluation."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from compliance.errors import FixtureError
from compliance.timeout import Timeout

_BLOCK = 4096  # poses per vectorised block


def check_poses(
    positions: np.ndarray,
    rotations: np.ndarray,
    velocities: np.ndarray,
    angular_velocities: np.ndarray,
) -> int:
    """Check the shapes of a batch of poses; return the batch size N."""
    count = positions.shape[0] if positions.ndim == 2 else -1
    expected = {
        "positions": (positions, (count, 3)),
        "rotations": (rotations, (count, 3, 3)),
        "velocities": (velocities, (count, 3)),
        "angular_velocities": (angular_velocities, (count, 3)),
    }
    for what, (array, shape) in expected.items():
        if array.shape != shape or count < 0:
            raise FixtureError(f"{what}: expected shape (N, ...) = {shape}, got {array.shape}")
    return count


class Fixture(ABC):
    """A virtual fixture rendered on the master: pose and twist in, world wrench [f; tau] out.

    Inputs are world-frame numpy arrays: position (3,) in m, rotation (3, 3), velocity (3,) in
    m/s, angular velocity (3,) in rad/s. The output is a new (6,) array [N, N, N, N m, N m, N m].
    `evaluate` counts one cycle of the timeout (seed slide 104); once it has run out the fixture
    returns zeros until `refresh` re-arms it.
    """

    def __init__(self, name: str, timeout_cycles: int | None) -> None:
        if not isinstance(name, str) or not name:
            raise FixtureError(f"name: expected a non-empty string, got {name!r}")
        self.name = name
        self.timeout = Timeout(timeout_cycles)
        self.configured_cycles = self.timeout.remaining  # what `rearm` restores

    @property
    def remaining_cycles(self) -> int | None:
        return self.timeout.remaining

    def refresh(self, cycles: int | None) -> None:
        """Re-arm the timeout with `cycles` (None: never expires)."""
        self.timeout.refresh(cycles)

    def rearm(self) -> None:
        """Re-arm the timeout with the configured number of cycles (an updater's heartbeat)."""
        self.timeout.refresh(self.configured_cycles)

    def evaluate(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        velocity: np.ndarray,
        angular_velocity: np.ndarray,
    ) -> np.ndarray:
        if not self.timeout.tick():
            return np.zeros(6)
        return self._wrench(position, rotation, velocity, angular_velocity)

    def evaluate_many(
        self,
        positions: np.ndarray,
        rotations: np.ndarray,
        velocities: np.ndarray,
        angular_velocities: np.ndarray,
        *,
        count_timeout: bool = True,
    ) -> np.ndarray:
        """Evaluate N poses at once, (N, 6) out.

        With `count_timeout` the result equals N consecutive `evaluate` calls, timeout included;
        without it the timeout is neither consulted nor counted (a field for analysis and plots).
        """
        count = check_poses(positions, rotations, velocities, angular_velocities)
        acting = self.timeout.tick_many(count) if count_timeout else count
        wrenches = np.zeros((count, 6))
        # In blocks that stay in cache: the law makes a dozen passes over its temporaries.
        for start in range(0, acting, _BLOCK):
            block = slice(start, min(start + _BLOCK, acting))
            wrenches[block] = self._wrench_many(
                positions[block], rotations[block], velocities[block], angular_velocities[block]
            )
        return wrenches

    @abstractmethod
    def _wrench(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        velocity: np.ndarray,
        angular_velocity: np.ndarray,
    ) -> np.ndarray: ...

    @abstractmethod
    def _wrench_many(
        self,
        positions: np.ndarray,
        rotations: np.ndarray,
        velocities: np.ndarray,
        angular_velocities: np.ndarray,
    ) -> np.ndarray: ...
