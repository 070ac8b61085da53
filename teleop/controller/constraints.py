"""Constraints in the seed's form H J dq >= h (slides 56, 62-65, 74, 86, 89), as rows per cycle.

Every constraint here acts on points of the tool or on its rotation, so its rows are
coefficients C (k, 6) on the tip twist [dp; dtheta] (world-aligned at the tip) times the tip
Jacobian: H J = C J_tip. A constraint writes C and h; the controller multiplies by J_tip once
for all of them.

Rows are written normalized: each coefficient row has unit norm (a zero row stays zero), so its
bound is a distance in m (or an angle in rad) along a unit direction of tip motion, whatever the
constraint's natural units (the tip-direction row is m^2 in the seed). A solver's absolute
tolerance then means the same on every row, and a soft row's slack is in m.

Hard rows must hold; soft rows get a slack s >= 0 (slides 69-70): H J dq + s >= h,
0 <= s <= s_up, cost eta s^2.

Two kinds:
- fixed rows (`fixed()` gives their `FixedForm`): C constant and h = h0 - K p_tip with K (k, 3)
  constant: half-spaces fixed in the world (planes on the tip, polyhedra, point/line/plane
  fixtures) and constant rows. A compiled cycle evaluates all of them in one product.
- the others write C and h each cycle (`write`): shaft points, the RCM, other slaves, meshes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.so3 import perpendicular_basis, perpendicular_rows, skew, unit
from teleop.controller.state import CycleState


@dataclass(frozen=True)
class Rows:
    matrix: np.ndarray  # (k, n): H J, on dq
    bound: np.ndarray  # (k,): h
    labels: tuple[str, ...]
    coefficients: np.ndarray  # (k, 6): H, on the tip twist; unit rows


@dataclass(frozen=True)
class Softness:
    """How a soft constraint yields: slack cost eta (per m of the normalized row, squared) and
    bound (m)."""

    cost: float
    slack_limit: float


@dataclass(frozen=True)
class FixedForm:
    """Rows C [dp; dtheta] >= h0 - K p_tip with constant, normalized C (k, 6), h0 (k,), K (k, 3)."""

    coefficients: np.ndarray
    offsets: np.ndarray
    gain: np.ndarray

    @staticmethod
    def normalized(coefficients, offsets, gain) -> FixedForm:
        coefficients, offsets = np.array(coefficients, dtype=float), np.array(offsets, dtype=float)
        norms = np.sqrt(np.einsum("ij,ij->i", coefficients, coefficients))
        norms[norms == 0.0] = 1.0
        return FixedForm(
            coefficients / norms[:, None], offsets / norms, np.array(gain, dtype=float) / norms[:, None]
        )

    def write(self, tip_position: np.ndarray, coefficients: np.ndarray, bound: np.ndarray) -> int:
        coefficients[:] = self.coefficients
        np.subtract(self.offsets, self.gain @ tip_position, out=bound)
        return len(self.offsets)


class Constraint:
    """`row_count` rows at most; `write` fills the first k of them and returns k (the number
    of rows may vary per cycle only for constraints that say so with `variable_rows`).

    `write` gets the same buffer views every cycle, zeroed before the first call, so columns
    that are zero for good (a point constraint's rotation part) need not be rewritten."""

    name: str
    soft: Softness | None = None
    variable_rows = False

    @property
    def row_count(self) -> int:
        return len(self.labels())

    def labels(self) -> tuple[str, ...]:
        """Labels of the rows written by the last `write` (all of them for fixed counts)."""
        raise NotImplementedError

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        raise NotImplementedError

    def fixed(self) -> FixedForm | None:
        """The constant form of the rows, when they have one (a compiled cycle then evaluates
        them together with the other fixed rows)."""
        return None

    def rows(self, state: CycleState) -> Rows:
        coefficients, bound = np.zeros((self.row_count, 6)), np.zeros(self.row_count)
        k = self.write(state, coefficients, bound)
        return Rows(coefficients[:k] @ state.jacobian, bound[:k], self.labels()[:k], coefficients[:k])


class FixedRows(Constraint):
    """A constraint whose rows are a `FixedForm`, set by `_fix(C, h0, K, labels)` in the
    subclass's `__post_init__`."""

    def _fix(self, coefficients, offsets, gain, labels) -> None:
        object.__setattr__(self, "_fixed", FixedForm.normalized(coefficients, offsets, gain))
        object.__setattr__(self, "_labels", tuple(labels))

    def fixed(self) -> FixedForm:
        return self._fixed

    def labels(self) -> tuple[str, ...]:
        return self._labels

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        return self._fixed.write(state.tip_position, coefficients, bound)


def _on_position(directions: np.ndarray) -> np.ndarray:
    """Coefficients [directions, 0]: rows on the tip's translation."""
    return np.hstack((directions, np.zeros((len(directions), 3))))


def _band_rows(directions6: np.ndarray, error_at_zero: np.ndarray, gain: np.ndarray, tolerance: float):
    """e - tol <= C x <= e + tol as C x >= e - tol and -C x >= -e - tol, e = e0 - K p."""
    coefficients = np.vstack((directions6, -directions6))
    offsets = np.concatenate((error_at_zero - tolerance, -error_at_zero - tolerance))
    return coefficients, offsets, np.vstack((gain, -gain))


_ONES = np.ones(1)  # unit norms, broadcast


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


@dataclass(frozen=True)
class TipDirection(FixedRows):
    """Slide 56: dP_des^T dP_tip >= threshold (m^2): the tip may not move against the desired
    motion direction. `desired` is the desired tip displacement this cycle (m). Normalized:
    dP_des_hat^T dP_tip >= threshold / |dP_des|."""

    name: str
    desired: np.ndarray
    threshold: float = 0.0
    soft: Softness | None = None

    def __post_init__(self) -> None:
        desired = np.asarray(self.desired, dtype=float)[None, :]
        self._fix(_on_position(desired), [self.threshold], np.zeros((1, 3)), (self.name,))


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

    def __post_init__(self) -> None:
        normals = np.asarray(self.normals, dtype=float)
        offsets = np.einsum("ij,ij->i", normals, np.asarray(self.points, dtype=float))
        object.__setattr__(self, "_unit_normals", normals / np.linalg.norm(normals, axis=1, keepdims=True))
        object.__setattr__(self, "_limits", (self.margin + offsets) / np.linalg.norm(normals, axis=1))
        labels = [
            f"{self.name}[plane {b}, point {k}]"
            for k in range(len(self.shaft_points))
            for b in range(len(self.normals))
        ]
        object.__setattr__(self, "_labels", tuple(labels))
        fixed = None
        if tuple(self.shaft_points) == (0.0,):  # the tip alone: half-spaces fixed in the world
            fixed = FixedForm.normalized(_on_position(normals), self.margin + offsets, normals)
        object.__setattr__(self, "_fixed", fixed)

    def labels(self) -> tuple[str, ...]:
        return self._labels

    def fixed(self) -> FixedForm | None:
        return self._fixed

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        if self._fixed is not None:
            return self._fixed.write(state.tip_position, coefficients, bound)
        count, normals, axis = len(self._unit_normals), self._unit_normals, state.tool_axis
        for k, distance in enumerate(self.shaft_points):
            rows = slice(k * count, (k + 1) * count)
            norms = shaft_coefficients(normals, distance, axis, coefficients[rows])
            point = state.tip_position - distance * axis
            np.subtract(self._limits, normals @ point, out=bound[rows])
            if distance != 0.0:
                coefficients[rows] /= norms[:, None]
                bound[rows] /= norms
        return len(self._labels)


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
class StayWithinSphere(FixedRows):
    """Slides 36-37, 74: the tip within `radius` (m) of `center`, the sphere replaced by the
    circumscribed polyhedron of n x m (+2 polar) faces: u_j^T (P + dP - c) <= r for each
    direction u_j, i.e. -u_j^T dP >= u_j^T P - (u_j^T c + r). Finer polyhedra cut less of the
    corners: the error shrinks with n x m."""

    name: str
    center: np.ndarray
    radius: float
    latitudes: int = 4
    longitudes: int = 4
    soft: Softness | None = None
    directions: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        directions = polyhedron_directions(self.latitudes, self.longitudes)
        object.__setattr__(self, "directions", directions)
        reach = directions @ np.asarray(self.center, dtype=float) + self.radius
        labels = [f"{self.name}[{j}]" for j in range(len(directions))]
        self._fix(_on_position(-directions), -reach, -directions, labels)


@dataclass(frozen=True)
class StayOnPoint(FixedRows):
    """Slide 62: the tip stays at (moves onto) `point`: |P + dP - point| <= tolerance per axis,
    as two-sided rows. The tolerance (m) keeps the fixture a band rather than an equality that
    rounding alone could violate."""

    name: str
    point: np.ndarray
    tolerance: float = 1e-6
    soft: Softness | None = None

    def __post_init__(self) -> None:
        identity = np.eye(3)
        point = np.asarray(self.point, dtype=float)
        self._fix(
            *_band_rows(_on_position(identity), point, identity, self.tolerance),
            _band_labels(self.name, "xyz"),
        )


def _band_labels(name: str, axes: str) -> tuple[str, ...]:
    return tuple(f"{name}[{a}>=]" for a in axes) + tuple(f"{name}[{a}<=]" for a in axes)


@dataclass(frozen=True)
class MoveAlongLine(FixedRows):
    """Slide 62: the tip stays on the line through `point` along `direction`: its two lateral
    errors stay within `tolerance` (m) and go there if outside; motion along the line is free."""

    name: str
    point: np.ndarray
    direction: np.ndarray
    tolerance: float = 1e-6
    soft: Softness | None = None

    def __post_init__(self) -> None:
        basis = perpendicular_basis(unit(self.direction, f"{self.name}.direction"))
        error = basis @ np.asarray(self.point, dtype=float)
        rows = _band_rows(_on_position(basis), error, basis, self.tolerance)
        self._fix(*rows, _band_labels(self.name, "uv"))


@dataclass(frozen=True)
class MoveAlongCurve(Constraint):
    """Slide 62: a polyline curve (N, 3), linearized each cycle as the line along the segment
    nearest the tip."""

    name: str
    curve: np.ndarray
    tolerance: float = 1e-6
    soft: Softness | None = None

    def __post_init__(self) -> None:
        curve = np.asarray(self.curve, dtype=float)
        segments = curve[1:] - curve[:-1]
        lines = [
            MoveAlongLine(self.name, s, d, self.tolerance) for s, d in zip(curve[:-1], segments, strict=True)
        ]
        object.__setattr__(self, "_lines", lines)
        object.__setattr__(self, "_starts", curve[:-1])
        object.__setattr__(self, "_squared_lengths", np.einsum("ij,ij->i", segments, segments))
        object.__setattr__(self, "_segments", segments)

    def labels(self) -> tuple[str, ...]:
        return self._lines[0].labels()

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        starts, tip = self._starts, state.tip_position
        t = np.clip(np.einsum("ij,ij->i", tip - starts, self._segments) / self._squared_lengths, 0, 1)
        nearest = starts + t[:, None] * self._segments
        i = int(np.argmin(np.einsum("ij,ij->i", nearest - tip, nearest - tip)))
        return self._lines[i].write(state, coefficients, bound)


@dataclass(frozen=True)
class StayOnPlane(FixedRows):
    """Slide 62: |n^T (P + dP - p0)| <= tolerance (m)."""

    name: str
    point: np.ndarray
    normal: np.ndarray
    tolerance: float = 1e-6
    soft: Softness | None = None

    def __post_init__(self) -> None:
        n = unit(self.normal, f"{self.name}.normal")[None, :]
        error = n @ np.asarray(self.point, dtype=float)
        self._fix(*_band_rows(_on_position(n), error, n, self.tolerance), _band_labels(self.name, "n"))


@dataclass(frozen=True)
class RotateAboutLine(FixedRows):
    """Slide 62: the tool may rotate only about `axis` (world): the angular motion across the
    axis stays within `tolerance` rad per cycle."""

    name: str
    axis: np.ndarray
    tolerance: float = 1e-6  # rad per cycle
    soft: Softness | None = None

    def __post_init__(self) -> None:
        basis = perpendicular_basis(unit(self.axis, f"{self.name}.axis"))
        on_rotation = np.hstack((np.zeros((2, 3)), basis))
        rows = _band_rows(on_rotation, np.zeros(2), np.zeros((2, 3)), self.tolerance)
        self._fix(*rows, _band_labels(self.name, "uv"))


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

    def __post_init__(self) -> None:
        object.__setattr__(self, "_port", tuple(np.asarray(self.port, dtype=float).tolist()))
        labels = tuple(f"{self.name}[{side}]" for side in ("+u", "+v", "-u", "-v"))
        object.__setattr__(self, "_labels", labels)

    def labels(self) -> tuple[str, ...]:
        return self._labels

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        # The shaft point nearest the port, a m behind the tip (clipped to the shaft), moves by
        # J_v dq - a dtheta x axis: along u by u^T J_v dq - a v^T J_w dq, along v by
        # v^T J_v dq + a u^T J_w dq. Four (4, 6) coefficient rows in floats, each of norm
        # sqrt(1 + a^2) before the scaling.
        ax, ay, az = state.tip_rotation[:, 2].tolist()
        px, py, pz = state.tip_position.tolist()
        ox, oy, oz = self._port
        a = min(max((px - ox) * ax + (py - oy) * ay + (pz - oz) * az, 0.0), self.shaft_length)
        (ux, uy, uz), (vx, vy, vz) = perpendicular_rows(ax, ay, az)
        scale = 1.0 / (1.0 + a * a) ** 0.5
        ux, uy, uz, vx, vy, vz = ux * scale, uy * scale, uz * scale, vx * scale, vy * scale, vz * scale
        avx, avy, avz, aux, auy, auz = a * vx, a * vy, a * vz, a * ux, a * uy, a * uz
        coefficients.reshape(-1)[:] = [
            *(-ux, -uy, -uz, avx, avy, avz),
            *(-vx, -vy, -vz, -aux, -auy, -auz),
            *(ux, uy, uz, -avx, -avy, -avz),
            *(vx, vy, vz, aux, auy, auz),
        ]
        sx, sy, sz = px - a * ax - ox, py - a * ay - oy, pz - a * az - oz
        eu, ev, tol = ux * sx + uy * sy + uz * sz, vx * sx + vy * sy + vz * sz, self.tolerance * scale
        bound[:] = [eu - tol, ev - tol, -eu - tol, -ev - tol]
        return 4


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
        object.__setattr__(self, "_moving", bool(self.other_motions.any()))
        object.__setattr__(self, "_labels", tuple(f"{self.name}[{i}]" for i in range(len(self.other_points))))
        k = len(self.other_points)  # scratch buffers for write()
        object.__setattr__(self, "_separation", np.zeros((k, 3)))
        object.__setattr__(self, "_squares", np.zeros((k, 3)))
        object.__setattr__(self, "_distance", np.zeros((k, 1)))
        object.__setattr__(self, "_distance_flat", self._distance[:, 0])
        object.__setattr__(self, "_ones", np.ones(3))

    def labels(self) -> tuple[str, ...]:
        return self._labels

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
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
