"""Fixtures named after what they do for the user, each a constructor over the general fixture.

Magnitudes are positive (stiffness N/m or N m/rad, damping N s/m or N m s/rad); they become the
seed's negative gains here (slide 104).
"""

from __future__ import annotations

from compliance.compliance_fixture import ComplianceFixture
from compliance.gains import SignedGains, as_vector3
from compliance.surface_fixture import check_magnitude
from core.so3 import frame_from_z_axis, unit


def point_attractor(
    name: str, point: object, *, stiffness: float, damping: float = 0.0, timeout_cycles: int | None = None
) -> ComplianceFixture:
    """A spring of `stiffness` pulling the tool toward `point` (world, m) on every axis."""
    k = -check_magnitude(stiffness, "stiffness", "N/m")
    b = -check_magnitude(damping, "damping", "N s/m")
    return ComplianceFixture(
        name,
        position_origin=as_vector3(point, "point"),
        stiffness=SignedGains.symmetric((k, k, k)),
        damping=SignedGains.symmetric((b, b, b)),
        timeout_cycles=timeout_cycles,
    )


def line_guidance(
    name: str,
    point: object,
    direction: object,
    *,
    stiffness: float,
    damping: float = 0.0,
    timeout_cycles: int | None = None,
) -> ComplianceFixture:
    """Free along the line through `point` with `direction`, a spring across it (both axes)."""
    k = -check_magnitude(stiffness, "stiffness", "N/m")
    b = -check_magnitude(damping, "damping", "N s/m")
    return ComplianceFixture(
        name,
        position_rotation=frame_from_z_axis(unit(direction, "direction")),
        position_origin=as_vector3(point, "point"),
        stiffness=SignedGains.symmetric((k, k, 0.0)),
        damping=SignedGains.symmetric((b, b, 0.0)),
        timeout_cycles=timeout_cycles,
    )


def plane_forbidden_region(
    name: str,
    point: object,
    normal: object,
    *,
    stiffness: float,
    damping: float = 0.0,
    timeout_cycles: int | None = None,
) -> ComplianceFixture:
    """A wall: free on the side `normal` points to, a spring (and damper) beyond the plane."""
    k = -check_magnitude(stiffness, "stiffness", "N/m")
    b = -check_magnitude(damping, "damping", "N s/m")
    return ComplianceFixture(
        name,
        position_rotation=frame_from_z_axis(unit(normal, "normal")),
        position_origin=as_vector3(point, "point"),
        stiffness=SignedGains((0.0, 0.0, k), (0.0, 0.0, 0.0)),
        damping=SignedGains((0.0, 0.0, b), (0.0, 0.0, 0.0)),
        timeout_cycles=timeout_cycles,
    )


def orientation_guidance(
    name: str,
    axis: object,
    *,
    stiffness: float,
    damping: float = 0.0,
    timeout_cycles: int | None = None,
) -> ComplianceFixture:
    """Keep the tool's z axis (the shaft) along the world `axis`, free to spin about it.

    R_o has `axis` as its z axis, so a tool spun about it has theta = [0, 0, angle] and feels
    nothing; a tilt gives theta_x, theta_y and a restoring torque of `stiffness` N m/rad.
    """
    k = -check_magnitude(stiffness, "stiffness", "N m/rad")
    b = -check_magnitude(damping, "damping", "N m s/rad")
    return ComplianceFixture(
        name,
        orientation_rotation=frame_from_z_axis(unit(axis, "axis")),
        orientation_stiffness=SignedGains.symmetric((k, k, 0.0)),
        orientation_damping=SignedGains.symmetric((b, b, 0.0)),
        timeout_cycles=timeout_cycles,
    )


__all__ = ["line_guidance", "orientation_guidance", "plane_forbidden_region", "point_attractor"]
