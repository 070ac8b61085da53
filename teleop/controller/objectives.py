"""Weighted least-squares objectives (seed slides 37, 55, 88): ||W (A dq - b)||^2 each.

Every objective has one signature, `term(state, targets) -> Term`. What the assembler may
precompute it declares with `precompute(nv)` instead of being recognized by type:
- `TipRows(weights)`: the term is W (J_tip dq - targets.tip) with a constant W; the cycle writes
  sqrt(2) W J_tip into its objective rows and never calls `term`;
- `ConstantHessian(matrix, weights, moving_target)`: A and W depend on neither q nor the targets,
  so 2 A^T W^2 A is computed once; `term` is called only for b, and not at all when b = 0 for
  good (`moving_target` False);
- None: `term` every cycle.

Every term is on dq, a tangent vector of model.nv coordinates; joint-space terms are sized by
nv, and an error between configurations is pin.difference (nv), so models with nq != nv
(continuous joints, a free-flyer root) work.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np
import pinocchio as pin

from core.so3 import skew
from teleop.controller.state import CycleState


@dataclass(frozen=True)
class Term:
    matrix: np.ndarray  # A (k, n) on dq
    target: np.ndarray  # b (k,)
    weights: np.ndarray  # W diagonal (k,)


@cache
def _identity(n: int) -> np.ndarray:
    """The (n, n) identity, shared and read-only: joint-space terms return it every cycle."""
    identity = np.eye(n)
    identity.flags.writeable = False
    return identity


@cache
def _constant(n: int, value: float) -> np.ndarray:
    """np.full(n, value), shared and read-only: constant weights returned every cycle."""
    weights = np.full(n, value)
    weights.flags.writeable = False
    return weights


def _no_motion() -> np.ndarray:
    return np.zeros(6)


@dataclass(frozen=True)
class Targets:
    """What the objectives track this cycle. `tip` (6,): the desired tip displacement over the
    cycle, [dp (m); dtheta (rad)] in the world frame at the tip (slide 55); `pose`: the tip's
    target pose in the world (None: each PoseTracking keeps its own); `posture` (nq,): the
    preferred joint positions (None: each PostureTarget keeps its own). The record is built
    once; a 1 kHz caller updates `tip` in place."""

    tip: np.ndarray = field(default_factory=_no_motion)
    pose: pin.SE3 | None = None
    posture: np.ndarray | None = None

    def __post_init__(self) -> None:
        if np.shape(self.tip) != (6,):
            raise ValueError(f"targets.tip: expected a (6,) tip displacement, got shape {np.shape(self.tip)}")


@dataclass(frozen=True)
class TipRows:
    """The term is W (J_tip dq - targets.tip) with this constant W (6,)."""

    weights: np.ndarray


@dataclass(frozen=True)
class ConstantHessian:
    """The term's A (k, n) and W (k,) are constant; b = 0 for good unless `moving_target`."""

    matrix: np.ndarray
    weights: np.ndarray
    moving_target: bool


class Objective:
    """The base of every objective: one term per cycle, and what of it is constant."""

    def term(self, state: CycleState, targets: Targets) -> Term:
        raise NotImplementedError

    def precompute(self, nv: int) -> TipRows | ConstantHessian | None:
        """What the assembler may compute once, for a model with `nv` velocities."""
        return None


@dataclass(frozen=True)
class TipTracking(Objective):
    """Slide 55: ||W_tip (J_tip dq - dP_tip_des)||, dP_des = [dp (m); dtheta (rad)] in the world
    frame at the tip for this cycle, weights per metre and per radian."""

    position_weight: float = 1.0
    orientation_weight: float = 0.1

    def __post_init__(self) -> None:
        weights = np.array([self.position_weight] * 3 + [self.orientation_weight] * 3)
        object.__setattr__(self, "_weights", weights)

    def term(self, state: CycleState, targets: Targets) -> Term:
        return Term(state.jacobian, targets.tip, self._weights)

    def precompute(self, nv: int) -> TipRows:
        return TipRows(self._weights)


@dataclass(frozen=True)
class KeepToolDirection(Objective):
    """Slide 37: ||alpha x R z|| -> 0, keep the tool axis along the unit vector alpha;
    linearized: alpha x (z + dtheta x z) = alpha x z - [alpha]x [z]x J_w dq."""

    direction: np.ndarray
    weight: float = 0.1

    def term(self, state: CycleState, targets: Targets) -> Term:
        alpha, z = self.direction, state.tool_axis
        matrix = -skew(alpha) @ skew(z) @ state.jacobian[3:]
        return Term(matrix, -np.cross(alpha, z), np.full(3, self.weight))


@dataclass(frozen=True)
class JointMotion(Objective):
    """||W_joints dq||: least extraneous joint motion, W = weight (per rad or per m of joint)."""

    weight: float = 1e-2

    def term(self, state: CycleState, targets: Targets) -> Term:
        n = state.model.nv
        return Term(_identity(n), np.zeros(n), np.full(n, self.weight))

    def precompute(self, nv: int) -> ConstantHessian:
        return ConstantHessian(np.eye(nv), np.full(nv, self.weight), moving_target=False)


@dataclass(frozen=True)
class StayFromJointLimits(Objective):
    """Pull each joint toward mid-range by `gain` of its offset per cycle (dimensionless);
    `lower`, `upper` (nq,): the position limits (the model's). A joint with nq != nv has no
    range along its velocity coordinates (`limits`): there the target is dq = 0."""

    lower: np.ndarray
    upper: np.ndarray
    gain: float = 0.01
    weight: float = 1e-3

    def term(self, state: CycleState, targets: Targets) -> Term:
        middle = 0.5 * (self.lower + self.upper)
        n, q_index = state.model.nv, state.q_index
        if q_index is None:
            offset = middle - state.q
        else:
            vector = q_index[q_index >= 0]
            offset = np.zeros(n)
            offset[q_index >= 0] = middle[vector] - state.q[vector]
        return Term(_identity(n), self.gain * offset, np.full(n, self.weight))

    def precompute(self, nv: int) -> ConstantHessian:
        return ConstantHessian(np.eye(nv), np.full(nv, self.weight), moving_target=True)


@dataclass(frozen=True)
class SingularityRegularization(Objective):
    """Slide 88: damping of dq that grows as the manipulability w = sqrt(det(J J^T)) falls below
    `threshold`: lambda^2 = lambda_max^2 (1 - w / threshold)^2 (Nakamura), zero above it."""

    threshold: float = 1e-3
    max_weight: float = 0.05

    def term(self, state: CycleState, targets: Targets) -> Term:
        jacobian = state.jacobian
        manipulability = float(np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0)))
        ratio = min(manipulability / self.threshold, 1.0)
        n = state.model.nv
        return Term(_identity(n), np.zeros(n), np.full(n, self.max_weight * (1.0 - ratio)))


class PoseTracking(Objective):
    """Track a target pose of the tip with the exact SE(3) error: ||W (J dq + gain e)|| with the
    body twist e = log6(T_tip^-1 T_target) and J = -Jlog6(T_target^-1 T_tip) J_body (the
    formulation of Pink's FrameTask, so both libraries solve the same problem). W = diag(cost),
    cost per metre and per radian. The target is `targets.pose` when given, else the one last
    set with `set_target`."""

    def __init__(
        self, target: pin.SE3, position_cost: float = 1.0, orientation_cost: float = 1.0, gain: float = 1.0
    ) -> None:
        self.target = target
        self.position_cost, self.orientation_cost, self.gain = position_cost, orientation_cost, gain
        self._costs = np.array([position_cost] * 3 + [orientation_cost] * 3)
        self._to_body = np.zeros((6, 6))  # diag(R^T, R^T): world-aligned -> body twists

    def set_target(self, target: pin.SE3) -> None:
        self.target = target

    def term(self, state: CycleState, targets: Targets) -> Term:
        target = self.target if targets.pose is None else targets.pose
        tip = state.data.oMf[state.tip_frame]
        error = pin.log6(tip.actInv(target)).vector
        # J_body = diag(R^T, R^T) J (`CycleState.body_jacobian`) folded into Jlog6's product;
        # the term is returned as (-A, -b), the same ||W (A dq - b)|| without two negations.
        to_body, rotation_t = self._to_body, tip.rotation.T
        to_body[:3, :3] = to_body[3:, 3:] = rotation_t
        matrix = pin.Jlog6(target.actInv(tip)).dot(to_body).dot(state.jacobian)
        return Term(matrix, self.gain * error, self._costs)

    def reference_term(self, state: CycleState, targets: Targets) -> Term:
        """`term` as first written (the readable form it keeps, to rounding: tested): the pose
        error's rate -Jlog6 J_body dq against gain times the error."""
        target = self.target if targets.pose is None else targets.pose
        tip = state.data.oMf[state.tip_frame]
        error = pin.log6(tip.actInv(target)).vector
        matrix = -pin.Jlog6(target.actInv(tip)) @ state.body_jacobian
        return Term(matrix, -self.gain * error, self._costs)


@dataclass(frozen=True)
class PostureTarget(Objective):
    """||W (dq - gain pin.difference(q, q_target))||, W = cost (per radian): a preferred
    posture, q_target (nq,) `targets.posture` when given, else `target`. The error is a tangent
    vector (nv,): q_target - q where nq == nv, the exact joint-space offset on the others."""

    target: np.ndarray
    cost: float = 1e-3
    gain: float = 1.0

    def term(self, state: CycleState, targets: Targets) -> Term:
        target = self.target if targets.posture is None else targets.posture
        error = pin.difference(state.model, state.q, target)
        return Term(_identity(len(error)), self.gain * error, _constant(len(error), self.cost))

    def precompute(self, nv: int) -> ConstantHessian:
        return ConstantHessian(_identity(nv), np.full(nv, self.cost), moving_target=True)
