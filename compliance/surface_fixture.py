"""Surface-following fixture (seed slide 105) over a plane, a sphere or a triangle mesh."""

from __future__ import annotations

import numpy as np

from compliance.base import Fixture
from compliance.compliance_fixture import ComplianceFixture
from compliance.errors import FixtureError
from compliance.gains import SignedGains
from compliance.surfaces import Surface
from core.checks import check_number
from core.so3 import frame_rows_from_z_axis, frames_from_z_axes


def check_magnitude(value: float, what: str, unit: str) -> float:
    """A magnitude >= 0 in `unit`, or FixtureError."""
    return check_number(value, f"{what} ({unit})", low=0.0, error=FixtureError)


class SurfaceFixture(Fixture):
    """Stay on a surface: a spring resists penetration, a bias force draws the tool toward it.

    Slide 105 as a compliance fixture whose frame is recomputed from the tool position at every
    evaluation: p_c = closest surface point, R_c z = outward normal, k(-) = [0, 0, -stiffness],
    g(+) = [0, 0, -bias], optional b(-) = [0, 0, -damping] against motion into the surface, all
    else zero. Magnitudes: stiffness N/m, bias N, damping N s/m.
    """

    def __init__(
        self,
        name: str,
        surface: Surface,
        *,
        stiffness: float,
        bias: float = 0.0,
        damping: float = 0.0,
        timeout_cycles: int | None = None,
    ) -> None:
        super().__init__(name, timeout_cycles)
        self.surface = surface
        self.stiffness = check_magnitude(stiffness, "stiffness", "N/m")
        self.bias = check_magnitude(bias, "bias", "N")
        self.damping = check_magnitude(damping, "damping", "N s/m")
        self.law = ComplianceFixture(
            name,
            stiffness=SignedGains((0.0, 0.0, -self.stiffness), (0.0, 0.0, 0.0)),
            bias=SignedGains((0.0, 0.0, 0.0), (0.0, 0.0, -self.bias)),
            damping=SignedGains((0.0, 0.0, -self.damping), (0.0, 0.0, 0.0)),
        )

    def _wrench(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        velocity: np.ndarray,
        angular_velocity: np.ndarray,
    ) -> np.ndarray:
        closest, normal = self.surface.closest(position)
        self.law.set_position_frame_unchecked(frame_rows_from_z_axis(*normal), closest)
        return self.law._wrench(position, rotation, velocity, angular_velocity)

    def _wrench_many(
        self,
        positions: np.ndarray,
        rotations: np.ndarray,
        velocities: np.ndarray,
        angular_velocities: np.ndarray,
    ) -> np.ndarray:
        closest, normals = self.surface.closest_many(positions)
        frames = frames_from_z_axes(np.ascontiguousarray(normals))
        return self.law.wrench_in_frames(
            frames, closest, positions, rotations, velocities, angular_velocities
        )
