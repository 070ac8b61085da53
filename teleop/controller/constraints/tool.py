"""Constraints on points of the tool against things that move with the cycle (seed slides 34,
89): rows of shaft points, the remote centre of motion, other slaves. Each writes its rows every
cycle (`write`); the rows are normalized (see `constraints.base`)."""

from __future__ import annotations

import math

import numpy as np

from core.so3 import perpendicular_rows, skew
from teleop.controller.constraints.base import Constraint, Softness
from teleop.controller.state import CycleState

_ONES = np.ones(1)  # unit norms, broadcast
_SEED_SOFTNESS = Softness(cost=1e4, slack_limit=0.001)  # slide 89: the collision row is soft


def shaft_coefficients(
    directions: np.ndarray, distance: float, axis: np.ndarray, out: np.ndarray
) -> np.ndarray:
    """Rows d_i^T J_k of the shaft point `distance` m behind the tip along the tool `axis`:
    J_k = J_v + distance [axis]x J_w, so C_i = [d_i, distance d_i^T [axis]x]. Written into `out`
    (k, 6) unnormalized; returns the row norms sqrt(1 + distance^2 |d_i x axis|^2) for unit d_i
    (a broadcastable 1 at distance 0)."""
    out[:, :3] = directions
    if distance == 0.0:
        out[:, 3:] = 0.0
        return _ONES
    np.matmul(directions, skew(axis), out=out[:, 3:])
    out[:, 3:] *= distance
    return np.sqrt(np.einsum("ij,ij->i", out, out))


class RemoteCenterOfMotion(Constraint):
    """Slide 34: the shaft passes within `tolerance` (m) of the entry `port`. The shaft point
    nearest the port must stay within the tolerance laterally, as a 4-face polyhedron (a square
    of half-width tolerance, inscribed so the true distance never exceeds sqrt(2) tolerance)."""

    def __init__(
        self, name: str, port: np.ndarray, tolerance: float, shaft_length: float, soft: Softness | None = None
    ) -> None:
        self.name, self.tolerance, self.shaft_length, self.soft = name, tolerance, shaft_length, soft
        self.port = np.asarray(port, dtype=float)
        self._port = tuple(self.port.tolist())  # floats: `write` works in scalars
        self._labels = tuple(f"{name}[{side}]" for side in ("+u", "+v", "-u", "-v"))

    def labels(self) -> tuple[str, ...]:
        return self._labels

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        # The shaft point nearest the port, a m behind the tip (clipped to the shaft), moves by
        # J_v dq - a dtheta x axis: along u by u^T J_v dq - a v^T J_w dq, along v by
        # v^T J_v dq + a u^T J_w dq. Four (4, 6) coefficient rows in floats, each of norm
        # sqrt(1 + a^2) before the scaling.
        (_, _, ax, px), (_, _, ay, py), (_, _, az, pz) = state.tip_pose[:3].tolist()  # [R | p]
        ox, oy, oz = self._port
        a = min(max((px - ox) * ax + (py - oy) * ay + (pz - oz) * az, 0.0), self.shaft_length)
        (ux, uy, uz), (vx, vy, vz) = perpendicular_rows(ax, ay, az)
        scale = 1.0 / (1.0 + a * a) ** 0.5
        ux, uy, uz, vx, vy, vz = ux * scale, uy * scale, uz * scale, vx * scale, vy * scale, vz * scale
        avx, avy, avz, aux, auy, auz = a * vx, a * vy, a * vz, a * ux, a * uy, a * uz
        coefficients.flat = [  # through the array itself: a reshape of a strided view is a copy
            *(-ux, -uy, -uz, avx, avy, avz),
            *(-vx, -vy, -vz, -aux, -auy, -auz),
            *(ux, uy, uz, -avx, -avy, -avz),
            *(vx, vy, vz, aux, auy, auz),
        ]
        sx, sy, sz = px - a * ax - ox, py - a * ay - oy, pz - a * az - oz
        eu, ev, tol = ux * sx + uy * sy + uz * sz, vx * sx + vy * sy + vz * sz, self.tolerance * scale
        bound[:] = [eu - tol, ev - tol, -eu - tol, -ev - tol]
        return 4


class SlaveCollision(Constraint):
    """Slide 89: ||d|| + dx_b . d_hat + v . d_hat + s >= d_safe, 0 <= s <= s_lim, between a
    point on this tool (`shaft_point` m behind the tip) and the nearest points of the other
    slave, (k, 3), which move by `other_motions` (k, 3) m this cycle. d points from the other
    slave to us, so the seed's v is minus the other's motion: the row is
    d_hat^T J dq + s >= d_safe - ||d|| + d_hat . (other's motion). Soft by the seed's definition."""

    def __init__(
        self,
        name: str,
        other_points: np.ndarray,
        other_motions: np.ndarray,
        safe_distance: float,
        shaft_point: float = 0.0,
        soft: Softness | None = _SEED_SOFTNESS,
    ) -> None:
        self.name, self.safe_distance, self.shaft_point, self.soft = name, safe_distance, shaft_point, soft
        self.other_points = np.atleast_2d(np.asarray(other_points, dtype=float))
        self.other_motions = np.atleast_2d(np.asarray(other_motions, dtype=float))
        self._moving = bool(self.other_motions.any())
        k = len(self.other_points)
        self._labels = tuple(f"{name}[{i}]" for i in range(k))
        # (point, motion) per row as floats, for `write`.
        self._others = list(zip(self.other_points.tolist(), self.other_motions.tolist(), strict=True))
        # Scratch buffers for `reference_write`, reused every cycle.
        self._separation = np.zeros((k, 3))
        self._squares = np.zeros((k, 3))
        self._distance = np.zeros((k, 1))
        self._distance_flat = self._distance[:, 0]
        self._ones = np.ones(3)

    def labels(self) -> tuple[str, ...]:
        return self._labels

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        """The rows in plain floats: a few points each cycle, where numpy's cost per call would
        be most of the work. `reference_write` is the same in arrays (tested to agree)."""
        (_, _, ax, px), (_, _, ay, py), (_, _, az, pz) = state.tip_pose[:3].tolist()  # [R | p]
        d, safe, moving = self.shaft_point, self.safe_distance, self._moving
        if d:
            px, py, pz = px - d * ax, py - d * ay, pz - d * az
        rows, bounds = [], []
        for (ox, oy, oz), (mx, my, mz) in self._others:
            ux, uy, uz = px - ox, py - oy, pz - oz
            distance = math.sqrt(ux * ux + uy * uy + uz * uz)
            if distance:  # nan included
                ux, uy, uz = ux / distance, uy / distance, uz / distance
            else:  # on the other slave's point: numpy's 0/0, a NaN row (not an exception)
                ux = uy = uz = math.nan
            b = safe - distance
            if moving:
                b += mx * ux + my * uy + mz * uz
            if d:  # [u, d (u x axis)] (`shaft_coefficients`), normalized
                cx, cy, cz = d * (uy * az - uz * ay), d * (uz * ax - ux * az), d * (ux * ay - uy * ax)
                norm = math.sqrt(ux * ux + uy * uy + uz * uz + cx * cx + cy * cy + cz * cz)
                rows += (ux / norm, uy / norm, uz / norm, cx / norm, cy / norm, cz / norm)
                b /= norm
            else:
                rows += (ux, uy, uz, 0.0, 0.0, 0.0)
            bounds.append(b)
        coefficients.flat = rows  # through the array itself: a reshape of a strided view is a copy
        bound[:] = bounds
        return len(bounds)

    def reference_write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        """`write` in numpy: the readable form of the rows."""
        if self.shaft_point:
            axis = state.tool_axis
            d_hat = self._separation
            np.subtract(state.tip_position - self.shaft_point * axis, self.other_points, out=d_hat)
        else:  # d_hat goes straight into the translation columns; the rotation ones stay 0
            d_hat = coefficients[:, :3]
            np.subtract(state.tip_position, self.other_points, out=d_hat)
        distance = self._distance
        np.multiply(d_hat, d_hat, out=self._squares)
        np.matmul(self._squares, self._ones, out=self._distance_flat)
        np.sqrt(distance, out=distance)
        np.divide(d_hat, distance, out=d_hat)
        np.subtract(self.safe_distance, self._distance_flat, out=bound)
        if self._moving:
            bound += np.einsum("ij,ij->i", self.other_motions, d_hat)
        if self.shaft_point:
            norms = shaft_coefficients(d_hat, self.shaft_point, axis, coefficients)
            coefficients /= norms[:, None]
            bound /= norms
        return len(self._labels)
