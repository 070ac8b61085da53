"""Kinematics of one control cycle, computed once and shared by every objective and constraint."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def skew(v: np.ndarray) -> np.ndarray:
    x, y, z = v.tolist()
    return np.array(((0.0, -z, y), (z, 0.0, -x), (-y, x, 0.0)))


class CycleState:
    """q, the tip pose and the tip Jacobian (world-aligned, at the tip) for one cycle.

    `point_jacobian(p)` gives the linear Jacobian (3, n) of the tool-fixed point currently at
    world position p: J_v - [p - p_tip]x J_w.
    """

    def __init__(self, model: pin.Model, tip_frame: int) -> None:
        self.model = model
        self.data = model.createData()
        self.tip_frame = tip_frame
        self.q = np.zeros(model.nq)
        self.tip_position = np.zeros(3)
        self.tip_rotation = np.eye(3)
        self.jacobian = np.zeros((6, model.nv))
        self._shaft_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def update(self, q: np.ndarray) -> None:
        """One pinocchio call: computeFrameJacobian runs the forward kinematics of the tip's
        chain and updates `data.oMf[tip_frame]` (other frames and `data.J` are not updated)."""
        self.q = q
        self.jacobian = pin.computeFrameJacobian(
            self.model, self.data, q, self.tip_frame, pin.LOCAL_WORLD_ALIGNED
        )
        pose = self.data.oMf[self.tip_frame].homogeneous  # a copy: data is overwritten next cycle
        self.tip_position, self.tip_rotation = pose[:3, 3], pose[:3, :3]
        if self._shaft_cache:
            self._shaft_cache = {}

    @property
    def tool_axis(self) -> np.ndarray:
        return self.tip_rotation[:, 2]

    @property
    def body_jacobian(self) -> np.ndarray:
        """The tip Jacobian in the tip frame (pinocchio's LOCAL): R^T on both halves."""
        rotation_t = self.tip_rotation.T
        return np.vstack((rotation_t @ self.jacobian[:3], rotation_t @ self.jacobian[3:]))

    def point_jacobian(self, point: np.ndarray) -> np.ndarray:
        return self.jacobian[:3] - skew(point - self.tip_position) @ self.jacobian[3:]

    def shaft_point(self, distance_from_tip: float) -> np.ndarray:
        return self.tip_position - distance_from_tip * self.tool_axis

    def shaft_point_and_jacobian(self, distance_from_tip: float) -> tuple[np.ndarray, np.ndarray]:
        """The shaft point `distance_from_tip` m behind the tip and its Jacobian, computed once
        per cycle however many constraints ask."""
        if distance_from_tip == 0.0:
            return self.tip_position, self.jacobian[:3]
        cached = self._shaft_cache.get(distance_from_tip)
        if cached is None:
            point = self.shaft_point(distance_from_tip)
            cached = (point, self.point_jacobian(point))
            self._shaft_cache[distance_from_tip] = cached
        return cached
