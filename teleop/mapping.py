"""Master -> slave motion mapping (dVRK conventions, REFERENCE.md §3).

Translation is relative and scaled (default 0.2); rotation is absolute with an offset captured
at engage, so the tool keeps the orientation it had. The start poses are re-captured at every
engage (after a clutch, a scale change or a lock change): the slave command never jumps.
Cooperative mode does not use this: there the handle wrench drives the tool through uForce
admittance (`scaling.CooperativeScaler`).
"""

from __future__ import annotations

import numpy as np


class TeleopMapping:
    def __init__(
        self, scale: float = 0.2, lock_translation: bool = False, lock_rotation: bool = False
    ) -> None:
        if not (isinstance(scale, int | float) and scale > 0):
            raise ValueError(f"mapping.scale: expected a number > 0, got {scale!r}")
        self.scale = float(scale)
        self.lock_translation, self.lock_rotation = lock_translation, lock_rotation
        self.engaged = False
        self._master_start = np.zeros(3)
        self._slave_start = np.zeros(3)
        self._slave_start_rotation = np.eye(3)
        self._offset = np.eye(3)
        self.desired_position = np.zeros(3)
        self.desired_rotation = np.eye(3)

    def engage(
        self,
        master_position: np.ndarray,
        master_rotation: np.ndarray,
        slave_position: np.ndarray,
        slave_rotation: np.ndarray,
    ) -> None:
        """Capture the start poses; from here the slave follows the master's motion."""
        self._master_start = master_position.copy()
        self._slave_start = slave_position.copy()
        self._slave_start_rotation = slave_rotation.copy()
        self._offset = master_rotation.T @ slave_rotation  # slave = master @ offset at engage
        self.desired_position, self.desired_rotation = slave_position.copy(), slave_rotation.copy()
        self.engaged = True

    def disengage(self) -> None:
        """Clutch in: the slave holds its last desired pose until the next engage."""
        self.engaged = False

    def set_scale(self, scale: float) -> None:
        if not scale > 0:
            raise ValueError(f"mapping.scale: expected a number > 0, got {scale!r}")
        self.scale = float(scale)
        self.engaged = False  # re-engage to re-capture the start poses

    def desired(
        self, master_position: np.ndarray, master_rotation: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The slave's desired tip pose (world); the held pose while disengaged."""
        if self.engaged:
            if not self.lock_translation:
                self.desired_position = self._slave_start + self.scale * (
                    master_position - self._master_start
                )
            if not self.lock_rotation:
                self.desired_rotation = master_rotation @ self._offset
        return self.desired_position, self.desired_rotation
