"""Constraints in the seed's form H J dq >= h (slides 56, 62-65, 74, 86, 89), as rows per cycle.

Each constraint returns `Rows(H_J, h, labels)` with H_J (k, n) acting on the joint increment dq
(rad or m over one cycle). Hard rows must hold; soft rows get a slack s >= 0 (slides 69-70):
H J dq + s >= h, 0 <= s <= s_up, cost eta s^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from teleop.controller.state import CycleState


@dataclass(frozen=True)
class Rows:
    matrix: np.ndarray  # (k, n): H J
    bound: np.ndarray  # (k,): h
    labels: tuple[str, ...]


@dataclass(frozen=True)
class Softness:
    """How a soft constraint yields: slack cost eta (per unit of the row, squared) and bound."""

    cost: float
    slack_limit: float


class Constraint:
    name: str
    soft: Softness | None = None

    def rows(self, state: CycleState) -> Rows:
        raise NotImplementedError

    def write(self, state: CycleState, matrix: np.ndarray, bound: np.ndarray) -> None:
        """Write the rows into preallocated views (the compiled cycle's path); the hot
        constraints implement this and derive `rows` from it, so their math exists once."""
        rows = self.rows(state)
        matrix[:] = rows.matrix
        bound[:] = rows.bound

    def _written_rows(self, state: CycleState, labels: tuple[str, ...]) -> Rows:
        matrix, bound = np.empty((len(labels), state.jacobian.shape[1])), np.empty(len(labels))
        self.write(state, matrix, bound)
        return Rows(matrix, bound, labels)


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _perpendicular_basis(axis: np.ndarray) -> np.ndarray:
    """Two unit vectors (2, 3) completing the unit `axis` to a right-handed frame."""
    ax, ay, az = axis.tolist()
    if abs(ax) <= abs(ay) and abs(ax) <= abs(az):
        ux, uy, uz = 0.0, az, -ay  # axis x e_x
    elif abs(ay) <= abs(az):
        ux, uy, uz = -az, 0.0, ax  # axis x e_y
    else:
        ux, uy, uz = ay, -ax, 0.0  # axis x e_z
    length = (ux * ux + uy * uy + uz * uz) ** 0.5
    ux, uy, uz = ux / length, uy / length, uz / length
    return np.array(((ux, uy, uz), (ay * uz - az * uy, az * ux - ax * uz, ax * uy - ay * ux)))


@dataclass(frozen=True)
class TipDirection(Constraint):
    """Slide 56: dP_des^T dP_tip >= threshold (m^2): the tip may not move against the desired
    motion direction. `desired` is the desired tip displacement this cycle (m)."""

    name: str
    desired: np.ndarray
    threshold: float = 0.0
    soft: Softness | None = None

    def rows(self, state: CycleState) -> Rows:
        return Rows(
            (self.desired @ state.jacobian[:3])[None, :], np.array([self.threshold]), (f"{self.name}",)
        )


@dataclass(frozen=True)
class BoundaryPlanes(Constraint):
    """Slide 56: n_b^T (P_k + dP_k - P_b) >= d for tool points k (distances behind the tip along
    the shaft, m) against planes (point P_b, unit normal n_b pointing to the allowed side)."""

    name: str
    points: np.ndarray  # (B, 3)
    normals: np.ndarray  # (B, 3)
    margin: float = 0.0
    shaft_points: tuple[float, ...] = (0.0,)
    soft: Softness | None = None

    def rows(self, state: CycleState) -> Rows:
        return self._written_rows(state, self._labels)

    def write(self, state: CycleState, matrix: np.ndarray, bound: np.ndarray) -> None:
        count = len(self.normals)
        for k, distance in enumerate(self.shaft_points):
            point, jacobian = state.shaft_point_and_jacobian(distance)
            rows = slice(k * count, (k + 1) * count)
            np.matmul(self.normals, jacobian, out=matrix[rows])
            np.subtract(self._margin_plus_offsets, self.normals @ point, out=bound[rows])

    def __post_init__(self) -> None:
        object.__setattr__(self, "_offsets", np.einsum("ij,ij->i", self.normals, self.points))
        object.__setattr__(self, "_margin_plus_offsets", self.margin + self._offsets)
        labels = [
            f"{self.name}[plane {b}, point {k}]"
            for k in range(len(self.shaft_points))
            for b in range(len(self.normals))
        ]
        object.__setattr__(self, "_labels", tuple(labels))


def polyhedron_directions(latitudes: int, longitudes: int) -> np.ndarray:
    """n x m unit directions on a sphere (slide 74), latitude bands excluding the poles, plus
    the two poles, so that the polyhedron is bounded."""
    polar = np.pi * (np.arange(latitudes) + 0.5) / latitudes
    azimuth = 2 * np.pi * np.arange(longitudes) / longitudes
    theta, phi = np.meshgrid(polar, azimuth, indexing="ij")
    band = np.stack((np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)), -1).reshape(
        -1, 3
    )
    return np.vstack((band, [[0, 0, 1.0], [0, 0, -1.0]]))


@dataclass(frozen=True)
class StayWithinSphere(Constraint):
    """Slides 36-37, 74: the tip within `radius` (m) of `center`, the sphere replaced by the
    circumscribed polyhedron of n x m (+2 polar) faces: u_j^T (P + dP - c) <= r for each
    direction u_j. Finer polyhedra cut less of the corners: the error shrinks with n x m."""

    name: str
    center: np.ndarray
    radius: float
    latitudes: int = 4
    longitudes: int = 4
    soft: Softness | None = None
    directions: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "directions", polyhedron_directions(self.latitudes, self.longitudes))
        object.__setattr__(self, "_labels", tuple(f"{self.name}[{j}]" for j in range(len(self.directions))))
        object.__setattr__(self, "_minus_directions", -self.directions)
        object.__setattr__(
            self, "_reach", self.directions @ np.asarray(self.center, dtype=float) + self.radius
        )

    def write(self, state: CycleState, matrix: np.ndarray, bound: np.ndarray) -> None:
        np.matmul(self._minus_directions, state.jacobian[:3], out=matrix)
        np.subtract(self.directions @ state.tip_position, self._reach, out=bound)

    def rows(self, state: CycleState) -> Rows:
        return self._written_rows(state, self._labels)


@dataclass(frozen=True)
class StayOnPoint(Constraint):
    """Slide 62: the tip stays at (moves onto) `point`: |P + dP - point| <= tolerance per axis,
    as two-sided rows. The tolerance (m) keeps the fixture a band rather than an equality that
    rounding alone could violate."""

    name: str
    point: np.ndarray
    tolerance: float = 1e-6
    soft: Softness | None = None

    def rows(self, state: CycleState) -> Rows:
        return _band(self.name, "xyz", state.jacobian[:3], self.point - state.tip_position, self.tolerance)


def _band(name: str, axes: str, matrix: np.ndarray, error: np.ndarray, tolerance: float) -> Rows:
    """error - tol <= M dq <= error + tol as rows M dq >= error - tol, -M dq >= -error - tol."""
    labels = tuple(f"{name}[{a}>=]" for a in axes) + tuple(f"{name}[{a}<=]" for a in axes)
    return Rows(
        np.concatenate((matrix, -matrix)), np.concatenate((error - tolerance, -error - tolerance)), labels
    )


@dataclass(frozen=True)
class MoveAlongLine(Constraint):
    """Slide 62: the tip stays on the line through `point` along `direction`: its two lateral
    errors stay within `tolerance` (m) and go there if outside; motion along the line is free."""

    name: str
    point: np.ndarray
    direction: np.ndarray
    tolerance: float = 1e-6
    soft: Softness | None = None

    def rows(self, state: CycleState) -> Rows:
        basis = _perpendicular_basis(_unit(self.direction))
        error = basis @ (self.point - state.tip_position)
        return _band(self.name, "uv", basis @ state.jacobian[:3], error, self.tolerance)


@dataclass(frozen=True)
class MoveAlongCurve(Constraint):
    """Slide 62: a polyline curve (N, 3), linearized each cycle as the line along the segment
    nearest the tip."""

    name: str
    curve: np.ndarray
    tolerance: float = 1e-6
    soft: Softness | None = None

    def rows(self, state: CycleState) -> Rows:
        starts, ends = self.curve[:-1], self.curve[1:]
        segment = ends - starts
        t = np.clip(
            np.einsum("ij,ij->i", state.tip_position - starts, segment)
            / np.einsum("ij,ij->i", segment, segment),
            0,
            1,
        )
        nearest = starts + t[:, None] * segment
        i = int(np.argmin(np.linalg.norm(nearest - state.tip_position, axis=1)))
        return MoveAlongLine(self.name, nearest[i], segment[i], self.tolerance, self.soft).rows(state)


@dataclass(frozen=True)
class StayOnPlane(Constraint):
    """Slide 62: |n^T (P + dP - p0)| <= tolerance (m)."""

    name: str
    point: np.ndarray
    normal: np.ndarray
    tolerance: float = 1e-6
    soft: Softness | None = None

    def rows(self, state: CycleState) -> Rows:
        n = _unit(self.normal)
        error = np.array([n @ (self.point - state.tip_position)])
        return _band(self.name, "n", (n @ state.jacobian[:3])[None, :], error, self.tolerance)


@dataclass(frozen=True)
class RotateAboutLine(Constraint):
    """Slide 62: the tool may rotate only about `axis` (world): the angular motion across the
    axis stays within `tolerance` rad per cycle."""

    name: str
    axis: np.ndarray
    tolerance: float = 1e-6  # rad per cycle
    soft: Softness | None = None

    def rows(self, state: CycleState) -> Rows:
        basis = _perpendicular_basis(_unit(self.axis))
        return _band(self.name, "uv", basis @ state.jacobian[3:], np.zeros(2), self.tolerance)


@dataclass(frozen=True)
class RemoteCenterOfMotion(Constraint):
    """Slide 34: the shaft passes within `tolerance` (m) of the entry `port`. The shaft point
    nearest the port must stay within the tolerance laterally, as a 4-face polyhedron (a square
    of half-width tolerance, inscribed so the true distance never exceeds sqrt(2) tolerance)."""

    name: str
    port: np.ndarray
    tolerance: float
    shaft_length: float
    soft: Softness | None = None

    def rows(self, state: CycleState) -> Rows:
        return self._written_rows(state, self._labels)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_port", tuple(np.asarray(self.port, dtype=float).tolist()))
        labels = tuple(f"{self.name}[{side}]" for side in ("+u", "+v", "-u", "-v"))
        object.__setattr__(self, "_labels", labels)

    def write(self, state: CycleState, matrix: np.ndarray, bound: np.ndarray) -> None:
        # The four rows as one (4, 6) coefficient matrix on the tip Jacobian, built in floats:
        # +u row: -(u J_v - along v J_w), +v row: -(v J_v + along u J_w), then their negatives.
        ax, ay, az = state.tip_rotation[:, 2].tolist()
        px, py, pz = state.tip_position.tolist()
        ox, oy, oz = self._port
        a = min(max((px - ox) * ax + (py - oy) * ay + (pz - oz) * az, 0.0), self.shaft_length)
        if abs(ax) <= abs(ay) and abs(ax) <= abs(az):  # u = axis x (least aligned world axis)
            ux, uy, uz = 0.0, az, -ay
        elif abs(ay) <= abs(az):
            ux, uy, uz = -az, 0.0, ax
        else:
            ux, uy, uz = ay, -ax, 0.0
        length = (ux * ux + uy * uy + uz * uz) ** 0.5
        ux, uy, uz = ux / length, uy / length, uz / length
        vx, vy, vz = ay * uz - az * uy, az * ux - ax * uz, ax * uy - ay * ux
        coefficients = np.array(
            (
                (-ux, -uy, -uz, a * vx, a * vy, a * vz),
                (-vx, -vy, -vz, -a * ux, -a * uy, -a * uz),
                (ux, uy, uz, -a * vx, -a * vy, -a * vz),
                (vx, vy, vz, a * ux, a * uy, a * uz),
            )
        )
        np.matmul(coefficients, state.jacobian, out=matrix)
        sx, sy, sz = px - a * ax - ox, py - a * ay - oy, pz - a * az - oz
        eu, ev, tol = ux * sx + uy * sy + uz * sz, vx * sx + vy * sy + vz * sz, self.tolerance
        bound[:] = (eu - tol, ev - tol, -eu - tol, -ev - tol)


@dataclass(frozen=True)
class SlaveCollision(Constraint):
    """Slide 89: ||d|| + dx_b . d_hat + v . d_hat + s >= d_safe, 0 <= s <= s_lim, between a
    point on this tool (`shaft_point` m behind the tip) and the nearest points of the other
    slave, (k, 3), which move by `other_motions` (k, 3) m this cycle. d points from the other
    slave to us, so the seed's v is minus the other's motion: the row is
    d_hat^T J dq + s >= d_safe - ||d|| + d_hat . (other's motion). Soft by the seed's definition."""

    name: str
    other_points: np.ndarray
    other_motions: np.ndarray
    safe_distance: float
    shaft_point: float = 0.0
    soft: Softness | None = Softness(cost=1e4, slack_limit=0.001)

    def __post_init__(self) -> None:
        object.__setattr__(self, "other_points", np.atleast_2d(np.asarray(self.other_points, dtype=float)))
        object.__setattr__(self, "other_motions", np.atleast_2d(np.asarray(self.other_motions, dtype=float)))
        object.__setattr__(self, "_labels", tuple(f"{self.name}[{i}]" for i in range(len(self.other_points))))

    def write(self, state: CycleState, matrix: np.ndarray, bound: np.ndarray) -> None:
        point, jacobian = state.shaft_point_and_jacobian(self.shaft_point)
        separation = point - self.other_points
        distance = np.sqrt(np.einsum("ij,ij->i", separation, separation))
        d_hat = separation / distance[:, None]
        np.matmul(d_hat, jacobian, out=matrix)
        np.subtract(self.safe_distance, distance, out=bound)
        if self.other_motions.any():
            bound += np.einsum("ij,ij->i", self.other_motions, d_hat)

    def rows(self, state: CycleState) -> Rows:
        return self._written_rows(state, self._labels)
