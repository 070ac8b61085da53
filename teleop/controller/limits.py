"""The joint limits as bounds on the QP's joint velocities q_dot (seed slide 86): the one
implementation, written each cycle by the assembler and read by
`ConstrainedController.joint_bounds`.

q_dot lives in the tangent space (model.nv coordinates); the position limits in the
configuration space (model.lowerPositionLimit / upperPositionLimit, one per q coordinate,
model.nq). They correspond coordinate by coordinate only for a joint with nq == nv (revolute,
prismatic, helical, translation, and composites of them): pinocchio integrates such a joint as
q + q_dot dt, so its position limit bounds its velocity coordinate. A joint with nq != nv has no
position range along its velocity coordinates: a continuous joint (nq = 2: cos, sin; nv = 1)
turns freely, and the ±1.01 that the URDF parser gives its two coordinates bound the unit
circle, not the angle; a spherical joint or a free flyer carries a quaternion. For those joints
the position bound is absent and only the velocity limit applies.
"""

from __future__ import annotations

import operator

import numpy as np
import pinocchio as pin


def tangent_limits(model: pin.Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lower, upper, q_index), each (nv,): the position limits along each velocity coordinate
    (-inf, inf where the module's rule finds none) and the configuration coordinate of each
    (-1 for the velocity coordinates of joints with nq != nv: gathered with it, q gives a
    value that infinite limits make irrelevant)."""
    nv = model.nv
    lower, upper = np.full(nv, -np.inf), np.full(nv, np.inf)
    q_index = np.full(nv, -1, dtype=np.intp)
    for joint in model.joints:
        if joint.nq == joint.nv and joint.nq > 0:
            q_part = slice(joint.idx_q, joint.idx_q + joint.nq)
            v_part = slice(joint.idx_v, joint.idx_v + joint.nv)
            lower[v_part] = model.lowerPositionLimit[q_part]
            upper[v_part] = model.upperPositionLimit[q_part]
            q_index[v_part] = np.arange(joint.idx_q, joint.idx_q + joint.nq)
    return lower, upper, q_index


class JointBounds:
    """Bounds on q_dot (rad/s or m/s, nv) at q: (limit - q) gain / dt for the lower and the upper
    position limit (gain in (0, 1]: the share of the distance to the limit one cycle may cover),
    both clipped to ± the velocity limit. Inside the range, lower <= 0 <= upper; outside a limit
    both bounds point back toward the range (recovery, not infeasibility). The limits are read
    from the model once, at construction."""

    def __init__(self, model: pin.Model, dt: float, gain: float, out: np.ndarray | None = None) -> None:
        """`out` (2, nv): where `write` puts [upper; lower] (a view into the QP's bounds)."""
        lower, upper, q_index = tangent_limits(model)
        speed = model.velocityLimit.copy()
        self.nv = model.nv
        # With nq == nv every joint is a vector-space one and q is used as it is.
        self._q_index = None if model.nq == model.nv else q_index
        self._limits = np.vstack((upper, lower))
        self._scale = gain / dt
        self._speed, self._minus_speed = speed, -speed
        self._speed_bounds = np.vstack((speed, -speed))
        # Where (limit - q) gain / dt is beyond the velocity limit on both sides, as floats.
        reach = speed * dt / gain
        self._interior_low = (lower + reach).tolist()
        self._interior_high = (upper - reach).tolist()
        self.out = np.zeros((2, self.nv)) if out is None else out
        self._at_speed_limits = False

    def write(self, q: np.ndarray) -> None:
        """[upper; lower] at q (nq,) into `out`. Far from every position limit the bounds are
        the velocity limits themselves: one comparison in floats instead of four array
        operations, and no write at all while they stay so."""
        if self._q_index is not None:
            q = q[self._q_index]
        values = q.tolist()
        # operator.le, not a Python function per joint: C calls only (nan is not within).
        if all(map(operator.le, self._interior_low, values)) and all(
            map(operator.le, values, self._interior_high)
        ):
            if not self._at_speed_limits:
                self.out[:] = self._speed_bounds
                self._at_speed_limits = True
        else:
            self._clip(q, self.out)
            self._at_speed_limits = False

    def __call__(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) at q (nq,), new arrays, by the general formula (what `write` gives, to
        rounding at the edge of its shortcut); `out` is untouched."""
        bounds = np.empty((2, self.nv))
        self._clip(q if self._q_index is None else q[self._q_index], bounds)
        return bounds[1], bounds[0]

    def _clip(self, q_tangent: np.ndarray, bounds: np.ndarray) -> None:
        np.subtract(self._limits, q_tangent, out=bounds)
        np.multiply(bounds, self._scale, out=bounds)
        np.minimum(bounds, self._speed, out=bounds)
        np.maximum(bounds, self._minus_speed, out=bounds)
