"""Weighted least-squares objectives (seed slides 37, 55, 88): ||W (A dq - b)||^2 each."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from teleop.controller.state import CycleState, skew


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

    def term(self, state: CycleState, desired: np.ndarray) -> Term:
        weights = np.r_[np.full(3, self.position_weight), np.full(3, self.orientation_weight)]
        return Term(state.jacobian, desired, weights)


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

    weight: float = 1e-3

    def term(self, state: CycleState) -> Term:
        n = state.q.shape[0]
        return Term(np.eye(n), np.zeros(n), np.full(n, self.weight))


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
