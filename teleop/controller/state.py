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
        self._shaft_cache = {}

    def update(self, q: np.ndarray) -> None:
        model, data = self.model, self.data
        self.q = q
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        placement = data.oMf[self.tip_frame]
        self.tip_position = placement.translation.copy()
        self.tip_rotation = placement.rotation.copy()
        self.jacobian = pin.getFrameJacobian(model, data, self.tip_frame, pin.LOCAL_WORLD_ALIGNED)
        self._shaft_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    @property
    def tool_axis(self) -> np.ndarray:
        return self.tip_rotation[:, 2]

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
