"""Weighted least-squares objectives (seed slides 37, 55, 88): ||W (A dq - b)||^2 each."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from core.so3 import skew
from teleop.controller.state import CycleState


@dataclass(frozen=True)
class Term:
    matrix: np.ndarray  # A (k, n) on dq
    target: np.ndarray  # b (k,)
    weights: np.ndarray  # W diagonal (k,)


@dataclass(frozen=True)
class TipTracking:
    """Slide 55: ||W_tip (J_tip dq - dP_tip_des)||, dP_des = [dp (m); dtheta (rad)] in the world
    frame at the tip for this cycle, weights per metre and per radian."""

    position_weight: float = 1.0
    orientation_weight: float = 0.1

    def __post_init__(self) -> None:
        weights = np.array([self.position_weight] * 3 + [self.orientation_weight] * 3)
        object.__setattr__(self, "_weights", weights)

    def term(self, state: CycleState, desired: np.ndarray) -> Term:
        return Term(state.jacobian, desired, self._weights)


@dataclass(frozen=True)
class KeepToolDirection:
    """Slide 37: ||alpha x R z|| -> 0, keep the tool axis along the unit vector alpha;
    linearized: alpha x (z + dtheta x z) = alpha x z - [alpha]x [z]x J_w dq."""

    direction: np.ndarray
    weight: float = 0.1

    def term(self, state: CycleState) -> Term:
        alpha, z = self.direction, state.tool_axis
        matrix = -skew(alpha) @ skew(z) @ state.jacobian[3:]
        return Term(matrix, -np.cross(alpha, z), np.full(3, self.weight))


@dataclass(frozen=True)
class JointMotion:
    """||W_joints dq||: least extraneous joint motion."""

    weight: float = 1e-2

    def term(self, state: CycleState) -> Term:
        n = state.q.shape[0]
        cached = self.__dict__.get("_cached")
        if cached is None or cached.target.shape[0] != n:
            cached = Term(np.eye(n), np.zeros(n), np.full(n, self.weight))
            object.__setattr__(self, "_cached", cached)
        return cached


@dataclass(frozen=True)
class StayFromJointLimits:
    """Pull each joint toward mid-range by `gain` of its offset per cycle (dimensionless)."""

    lower: np.ndarray
    upper: np.ndarray
    gain: float = 0.01
    weight: float = 1e-3

    def term(self, state: CycleState) -> Term:
        middle = 0.5 * (self.lower + self.upper)
        n = state.q.shape[0]
        return Term(np.eye(n), self.gain * (middle - state.q), np.full(n, self.weight))


@dataclass(frozen=True)
class SingularityRegularization:
    """Slide 88: damping of dq that grows as the manipulability w = sqrt(det(J J^T)) falls below
    `threshold`: lambda^2 = lambda_max^2 (1 - w / threshold)^2 (Nakamura), zero above it."""

    threshold: float = 1e-3
    max_weight: float = 0.05

    def term(self, state: CycleState) -> Term:
        jacobian = state.jacobian
        manipulability = float(np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0)))
        ratio = min(manipulability / self.threshold, 1.0)
        n = state.q.shape[0]
        return Term(np.eye(n), np.zeros(n), np.full(n, self.max_weight * (1.0 - ratio)))


class PoseTracking:
    """Track a target pose of the tip with the exact SE(3) error: ||W (J dq + gain e)|| with the
    body twist e = log6(T_tip^-1 T_target) and J = -Jlog6(T_target^-1 T_tip) J_body (the
    formulation of Pink's FrameTask, so both libraries solve the same problem). W = diag(cost),
    cost per metre and per radian. The target moves with `set_target`, so a compiled cycle can
    keep the objective."""

    def __init__(
        self, target: pin.SE3, position_cost: float = 1.0, orientation_cost: float = 1.0, gain: float = 1.0
    ) -> None:
        self.target = target
        self.position_cost, self.orientation_cost, self.gain = position_cost, orientation_cost, gain
        self._costs = np.array([position_cost] * 3 + [orientation_cost] * 3)

    def set_target(self, target: pin.SE3) -> None:
        self.target = target

    def term(self, state: CycleState) -> Term:
        tip = state.data.oMf[state.tip_frame]
        error = pin.log6(tip.actInv(self.target)).vector
        matrix = -pin.Jlog6(self.target.actInv(tip)) @ state.body_jacobian
        return Term(matrix, -self.gain * error, self._costs)


@dataclass(frozen=True)
class PostureTarget:
    """||W (dq + gain (q - q_target))||, W = cost (per radian): a preferred posture."""

    target: np.ndarray
    cost: float = 1e-3
    gain: float = 1.0

    def __post_init__(self) -> None:
        n = len(self.target)
        object.__setattr__(self, "_identity", np.eye(n))
        object.__setattr__(self, "_weights", np.full(n, self.cost))

    def term(self, state: CycleState) -> Term:
        return Term(self._identity, self.gain * (self.target - state.q), self._weights)
