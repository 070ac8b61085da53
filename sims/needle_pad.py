"""A suturing pad (seed slides 63-68): a Hunt-Crossley half-space pierced by a curved needle's
point, with marked entry and exit points.

The model (docs/study_suturing.md): the pad resists the needle POINT's penetration normal to its
surface, F = k d^n (1 + alpha d_dot) along the outward normal (sims/contact.py), d the point's
depth below the surface. The force is applied at the tool tip (the needle is rigid and held in
the tool; the moment of its 8-16 mm lever about the tip is not applied), so the tip sensor reads
it. What real needle-tissue forces would add: the cutting force at the point as it pierces
(a puncture peak, then a drop), friction along the needle's shaft inside the tissue, the
tissue's lateral stiffness against the shaft when the needle leaves its own circle (what makes
off-circle motion tear), and the tissue's deformation before puncture (the entry point moving).

The record (`tissue/needle_pad`, or `tissue/<name>/needle_pad`): the point's depth (m), the
force (N) and the needle point's world position (m): the suturing metrics find where it
crosses the surface from it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from core.needle import Needle
from core.so3 import rotation_rows
from sims.contact import HuntCrossleyParams, SlabContact
from sims.tissue import Vec3


class NeedlePadState(NamedTuple):
    depth: float
    force: float
    point_x: float
    point_y: float
    point_z: float


class NeedlePad(SlabContact):
    """A slab through `point` with outward `normal`, pressed by the needle point of the tool
    `pose_of` reads (an object with `tip_xyz()` and `tip_quaternion()`: the robot, or the hand's
    tool in freehand mode). `entry`, `exit` (m, world): the marked points, on the surface."""

    record = "needle_pad"
    labels = ("depth [m]", "force [N]", "needle point x [m]", "needle point y [m]", "needle point z [m]")

    def __init__(
        self,
        point: np.ndarray,
        normal: np.ndarray,
        params: HuntCrossleyParams,
        needle: Needle,
        entry: np.ndarray,
        exit_point: np.ndarray,
        tool,
    ) -> None:
        super().__init__(point, normal, params)
        self.needle, self.tool = needle, tool
        self.entry, self.exit = np.asarray(entry, dtype=float), np.asarray(exit_point, dtype=float)
        self._offset = tuple(needle.point_offset.tolist())
        self.needle_point = self._point_now()
        self._previous = self.needle_point

    def _point_now(self) -> Vec3:
        """The needle point (m, world) of the tool's pose now, in floats (every physics step)."""
        (r0, r1, r2) = rotation_rows(*self.tool.tip_quaternion())
        ox, oy, oz = self._offset
        tx, ty, tz = self.tool.tip_xyz()
        return (
            tx + r0[0] * ox + r0[1] * oy + r0[2] * oz,
            ty + r1[0] * ox + r1[1] * oy + r1[2] * oz,
            tz + r2[0] * ox + r2[1] * oy + r2[2] * oz,
        )

    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        """The pad's force (N, world) on the needle point, applied at the tip; the point's
        velocity by finite difference over the step."""
        point = self._point_now()
        (x, y, z), (px, py, pz) = point, self._previous
        self._previous = self.needle_point = point
        return super().force_at(point, ((x - px) / dt, (y - py) / dt, (z - pz) / dt), dt)

    def state(self) -> NeedlePadState:
        return NeedlePadState(self.depth, self.force_magnitude, *self.needle_point)
