"""Fixtures fixed in the world (seed slides 36-37, 56, 62, 74): half-spaces and planes on the
tip or shaft points, polyhedra, point, line, curve, plane and rotate-about-line fixtures. All but
the curve and the shaft planes have a `FixedForm` (constant rows, h = h0 - K p_tip)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from core.so3 import perpendicular_basis, unit
from teleop.controller.constraints.base import Constraint, FixedForm, FixedRows, Softness
from teleop.controller.constraints.tool import shaft_coefficients
from teleop.controller.state import CycleState


def _on_position(directions: np.ndarray) -> np.ndarray:
    """Coefficients [directions, 0]: rows on the tip's translation."""
    return np.hstack((directions, np.zeros((len(directions), 3))))


def _band_rows(directions6: np.ndarray, error_at_zero: np.ndarray, gain: np.ndarray, tolerance: float):
    """e - tol <= C x <= e + tol as C x >= e - tol and -C x >= -e - tol, e = e0 - K p."""
    coefficients = np.vstack((directions6, -directions6))
    offsets = np.concatenate((error_at_zero - tolerance, -error_at_zero - tolerance))
    return coefficients, offsets, np.vstack((gain, -gain))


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


class BoundaryPlanes(Constraint):
    """Slide 56: n_b^T (P_k + dP_k - P_b) >= d for tool points k (distances behind the tip along
    the shaft, m) against planes (point P_b, unit normal n_b pointing to the allowed side)."""

    def __init__(
        self,
        name: str,
        points: np.ndarray,
        normals: np.ndarray,
        margin: float = 0.0,
        shaft_points: tuple[float, ...] = (0.0,),
        soft: Softness | None = None,
    ) -> None:
        """`points`, `normals` (B, 3); `margin` (m) and `shaft_points` (m behind the tip)."""
        self.name, self.points, self.normals, self.margin = name, points, normals, margin
        self.shaft_points, self.soft = shaft_points, soft
        normals = np.asarray(normals, dtype=float)
        offsets = np.einsum("ij,ij->i", normals, np.asarray(points, dtype=float))
        self._unit_normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
        self._limits = (margin + offsets) / np.linalg.norm(normals, axis=1)
        self._labels = tuple(
            f"{name}[plane {b}, point {k}]" for k in range(len(shaft_points)) for b in range(len(normals))
        )
        self._fixed = None
        if tuple(shaft_points) == (0.0,):  # the tip alone: half-spaces fixed in the world
            self._fixed = FixedForm.normalized(_on_position(normals), margin + offsets, normals)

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


def _squared_distances(
    tip: np.ndarray, starts: np.ndarray, segments: np.ndarray, squared_lengths: np.ndarray
) -> np.ndarray:
    """The squared distance (m^2) from `tip` to each segment start + [0, 1] segment, (k,). The
    same floating-point operations on every row, so a subset of rows gives the same values."""
    t = np.clip(np.einsum("ij,ij->i", tip - starts, segments) / squared_lengths, 0, 1)
    offset = starts + t[:, None] * segments - tip
    return np.einsum("ij,ij->i", offset, offset)


class MoveAlongCurve(Constraint):
    """Slide 62: a polyline curve (N, 3), linearized each cycle as the line along the segment
    nearest the tip.

    The nearest segment is searched among candidates, not all N segments: those within
    2 SEARCH_RADIUS (+ a margin for rounding) of the nearest, chosen where the tip was
    (`_anchor`). While the tip stays within SEARCH_RADIUS of that point, every other segment
    is farther than the candidate nearest at the anchor (distances are 1-Lipschitz in the
    tip), so the candidates' argmin is the global one, the first of equals included
    (`nearest_segment_reference`); beyond it, all N are searched again."""

    SEARCH_RADIUS = 0.0005  # m
    _MARGIN = 1e-9  # m: far above the rounding of the distances

    def __init__(
        self, name: str, curve: np.ndarray, tolerance: float = 1e-6, soft: Softness | None = None
    ) -> None:
        """`tolerance` (m): the lateral band about the curve."""
        self.name, self.curve, self.tolerance, self.soft = name, curve, tolerance, soft
        curve = np.asarray(curve, dtype=float)
        segments = curve[1:] - curve[:-1]
        starts = curve[:-1]
        self._lines = [MoveAlongLine(name, s, d, tolerance) for s, d in zip(starts, segments, strict=True)]
        self._all = (starts, segments, np.einsum("ij,ij->i", segments, segments))
        self._anchor = (math.inf, math.inf, math.inf)  # none yet: search all at the first cycle
        self._candidates: tuple[np.ndarray, ...] = self._all
        self._candidate_index: list[int] = []

    def labels(self) -> tuple[str, ...]:
        return self._lines[0].labels()

    def path(self) -> np.ndarray:
        return np.asarray(self.curve, dtype=float)

    def nearest_segment_reference(self, tip: np.ndarray) -> int:
        """The segment nearest `tip` (the first of equals), among all of them."""
        return int(np.argmin(_squared_distances(tip, *self._all)))

    def nearest_segment(self, tip: np.ndarray) -> int:
        """`nearest_segment_reference`, among the candidates while the tip is near the anchor."""
        x, y, z = tip.tolist()
        ax, ay, az = self._anchor
        dx, dy, dz = x - ax, y - ay, z - az  # x * x, not x ** 2: inf (not OverflowError) for a huge tip
        if dx * dx + dy * dy + dz * dz <= self.SEARCH_RADIUS**2:  # False for nan and inf: search all
            return self._candidate_index[int(np.argmin(_squared_distances(tip, *self._candidates)))]
        squared = _squared_distances(tip, *self._all)
        nearest = int(np.argmin(squared))
        distances = np.sqrt(squared)
        reach = distances[nearest] + 2.0 * self.SEARCH_RADIUS + self._MARGIN
        if math.isfinite(reach):  # a non-finite tip searches all again next cycle
            index = np.flatnonzero(distances <= reach)
            self._candidates = tuple(part[index] for part in self._all)
            self._candidate_index = index.tolist()
            self._anchor = (x, y, z)
        return nearest

    def write(self, state: CycleState, coefficients: np.ndarray, bound: np.ndarray) -> int:
        return self._lines[self.nearest_segment(state.tip_position)].write(state, coefficients, bound)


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
