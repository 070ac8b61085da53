"""A curved suturing needle held at the tool tip (seed slides 63-66): a circular arc of radius r
spanning `arc` rad, its butt at the tip, its plane containing the tool axis.

In the tip frame (z along the tool axis): the needle's centre is at R_a(mount) r z (at mount 0
the needle hangs below the tool on its axis, its butt at the top of its circle), its axis (the
normal of its plane) is `axis`
(default -y), and its point is the butt rotated by `arc` about the axis through the centre. A
rotation of the tool about that axis through the centre moves the point along the needle's own
circle: the bite's ideal trajectory (slide 66: "a circle with radius equal to needle radius").

A tool-fixed point at world position p = p_tip + R o moves with the tip twist [dp; dtheta] as
dp - [R o]x dtheta: its velocity Jacobian is J_v - [R o]x J_w (`point_jacobian`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from core.so3 import skew


@dataclass(frozen=True)
class Needle:
    """`radius` (m; default 8 mm), `arc` (rad; default 3/8 of a circle, 135 degrees), `axis`
    (unit 3-vector in the tip frame, perpendicular to the tool axis z), `mount` (rad): the
    needle turned by this angle about its axis through the butt (0: its centre on the tool
    axis)."""

    radius: float = 0.008
    arc: float = 0.75 * math.pi
    axis: tuple[float, float, float] = (0.0, -1.0, 0.0)
    mount: float = 0.0
    center_offset: np.ndarray = field(init=False, repr=False, compare=False)
    point_offset: np.ndarray = field(init=False, repr=False, compare=False)
    # The named frames' offsets and the axis as an array, made once (read every tick).
    _offsets: dict = field(init=False, repr=False, compare=False)
    _axis: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.radius, float | int) and 0.0 < self.radius < math.inf):
            raise ValueError(f"needle.radius: expected metres > 0, got {self.radius!r}")
        if not (isinstance(self.arc, float | int) and 0.0 < self.arc < 2.0 * math.pi):
            raise ValueError(f"needle.arc: expected an angle in (0, 2 pi) rad, got {self.arc!r}")
        axis = np.asarray(self.axis, dtype=float)
        if axis.shape != (3,) or abs(np.linalg.norm(axis) - 1.0) > 1e-9 or abs(axis[2]) > 1e-9:
            raise ValueError(
                f"needle.axis: expected a unit vector across the tool axis (z = 0), got {self.axis!r}"
            )
        if not (isinstance(self.mount, float | int) and abs(self.mount) <= math.pi):
            raise ValueError(f"needle.mount: expected an angle in [-pi, pi] rad, got {self.mount!r}")
        mount = _rotation(axis, self.mount)
        center = mount @ np.array([0.0, 0.0, float(self.radius)])
        point = center + _rotation(axis, self.arc) @ (-center)
        for array in (axis, center, point):
            array.flags.writeable = False  # shared with every caller: read-only
        object.__setattr__(self, "center_offset", center)
        object.__setattr__(self, "point_offset", point)
        object.__setattr__(self, "_offsets", {"tip": _ORIGIN, "center": center, "point": point})
        object.__setattr__(self, "_axis", axis)

    def frame_offset(self, frame: str) -> np.ndarray:
        """The tip-frame offset (m) of a named needle frame: `tip` (the butt), `center`, `point`."""
        offset = self._offsets.get(frame)
        if offset is None:
            raise ValueError(f"needle frame {frame!r}: expected one of {', '.join(self._offsets)}")
        return offset

    def reference_frame_offset(self, frame: str) -> np.ndarray:
        """The readable form of `frame_offset` (the tests check they agree)."""
        offsets = {"tip": np.zeros(3), "center": self.center_offset, "point": self.point_offset}
        if frame not in offsets:
            raise ValueError(f"needle frame {frame!r}: expected one of {', '.join(offsets)}")
        return offsets[frame]

    def world_point(self, tip_pose: np.ndarray, frame: str = "point") -> np.ndarray:
        """World position (m) of `frame` for the tip pose world_T_tip (4, 4)."""
        return tip_pose[:3, 3] + tip_pose[:3, :3] @ self.frame_offset(frame)

    def world_axis(self, tip_pose: np.ndarray) -> np.ndarray:
        """The needle's axis (unit, world)."""
        return tip_pose[:3, :3] @ self._axis

    def point_jacobian(
        self, tip_pose: np.ndarray, tip_jacobian: np.ndarray, frame: str = "point"
    ) -> np.ndarray:
        """(3, n) velocity Jacobian of `frame` from the world-aligned tip Jacobian (6, n):
        J_v - [R o]x J_w."""
        arm = tip_pose[:3, :3] @ self.frame_offset(frame)
        return tip_jacobian[:3] - skew(arm) @ tip_jacobian[3:]


_ORIGIN = np.zeros(3)
_ORIGIN.flags.writeable = False


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: the rotation by `angle` (rad) about the unit `axis`."""
    k = skew(axis)
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def bite_geometry(
    needle: Needle, entry: np.ndarray, exit_point: np.ndarray, normal: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(ideal centre (m, world), bite axis (unit, world)) of a needle of `needle.radius` whose
    point enters at `entry` and leaves at `exit_point`, both on a surface of outward `normal`:
    the circle through both points in the plane containing them and the normal (slide 66), its
    centre above the surface at sqrt(r^2 - (d/2)^2) over the chord's midpoint; the bite is a
    positive rotation about u x n (u from entry to exit), which moves the point into the surface
    at the entry."""
    entry, exit_point = np.asarray(entry, dtype=float), np.asarray(exit_point, dtype=float)
    normal = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    chord = exit_point - entry
    half = 0.5 * float(np.linalg.norm(chord))
    if not 0.0 < half < needle.radius:
        raise ValueError(
            f"needle bite: the entry-exit distance {2 * half:.4g} m must be in"
            f" (0, 2 r = {2 * needle.radius:g} m)"
        )
    height = math.sqrt(needle.radius**2 - half**2)
    axis = np.cross(chord / (2 * half), normal)
    return 0.5 * (entry + exit_point) + height * normal, axis / np.linalg.norm(axis)
