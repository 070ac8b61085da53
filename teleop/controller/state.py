"""Kinematics of one control cycle, computed once and shared by every objective and constraint."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from teleop.controller.limits import tangent_limits


class CycleState:
    """q, the tip pose and the tip Jacobian (world-aligned, at the tip) for one cycle. A
    tool-fixed point at world position p moves with J_v - [p - p_tip]x J_w: constraints use
    that through their coefficients on the tip twist."""

    def __init__(self, model: pin.Model, tip_frame: int) -> None:
        self.model = model
        self.data = model.createData()
        self.tip_frame = tip_frame
        self.q = np.zeros(model.nq)
        # With nq != nv: the q coordinate of each velocity coordinate of a joint with nq == nv
        # (-1 for the others, see `limits`); None when every joint has nq == nv.
        self.q_index = None if model.nq == model.nv else tangent_limits(model)[2]
        self.jacobian = np.zeros((6, model.nv))
        # A reference into data.oMf (updated in place by every update), looked up once.
        self._tip_placement = self.data.oMf[tip_frame]
        self._pose: np.ndarray | None = np.eye(4)  # the tip's, copied when first read

    def update(self, q: np.ndarray) -> None:
        """One pinocchio call: computeFrameJacobian runs the forward kinematics of the tip's
        chain and updates `data.oMf[tip_frame]` (other frames and `data.J` are not updated)."""
        self.q = q
        self.jacobian = pin.computeFrameJacobian(
            self.model, self.data, q, self.tip_frame, pin.LOCAL_WORLD_ALIGNED
        )
        self._pose = None  # objectives that only use the Jacobian never copy the pose

    @property
    def tip_pose(self) -> np.ndarray:
        """world_T_tip (4, 4) at q; a copy, as data is overwritten next cycle."""
        if self._pose is None:
            self._pose = self._tip_placement.homogeneous
        return self._pose

    @property
    def tip_position(self) -> np.ndarray:
        """Tip position (3,) in the world, m."""
        return self.tip_pose[:3, 3]

    @property
    def tip_rotation(self) -> np.ndarray:
        """world_R_tip (3, 3)."""
        return self.tip_pose[:3, :3]

    @property
    def tool_axis(self) -> np.ndarray:
        return self.tip_rotation[:, 2]

    @property
    def body_jacobian(self) -> np.ndarray:
        """The tip Jacobian in the tip frame (pinocchio's LOCAL): R^T on both halves."""
        rotation_t = self.tip_rotation.T
        return np.vstack((rotation_t @ self.jacobian[:3], rotation_t @ self.jacobian[3:]))
