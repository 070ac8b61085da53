"""Region-matrix compliance fixture (seed slide 106): full 6x6 gains chosen by region."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from compliance.base import Fixture
from compliance.errors import ActiveGainError, FixtureError
from compliance.gains import as_vector3
from core.so3 import check_rotation, log3_many

_IDENTITY = np.eye(3)


def _matrix6(value: object, what: str) -> np.ndarray:
    array = np.array(value, dtype=float)
    if array.shape != (6, 6) or not np.all(np.isfinite(array)):
        raise FixtureError(f"{what}: expected a finite 6x6 matrix, got shape {array.shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class Region:
    """One region of local configuration space x = [q; theta] and its gains.

    Membership: every axis with `signs[i] = -1` has x_i <= 0, every axis with +1 has x_i > 0
    (0: either; all zeros is the whole space), and every half-space row holds,
    `halfspace_normals @ x <= halfspace_offsets`. Gains: [h; phi] = K x + B [v; omega_o] + bias,
    K in [N/m, N/rad; N m/m, N m/rad], B likewise per m/s and rad/s, bias [N; N m].
    """

    stiffness: np.ndarray
    damping: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    bias: np.ndarray = field(default_factory=lambda: np.zeros(6))
    signs: np.ndarray = field(default_factory=lambda: np.zeros(6))
    halfspace_normals: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    halfspace_offsets: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        object.__setattr__(self, "stiffness", _matrix6(self.stiffness, "stiffness"))
        object.__setattr__(self, "damping", _matrix6(self.damping, "damping"))
        bias = np.array(self.bias, dtype=float).reshape(-1)
        if bias.shape != (6,) or not np.all(np.isfinite(bias)):
            raise FixtureError(f"bias: expected 6 finite numbers, got {self.bias!r}")
        signs = np.array(self.signs, dtype=float).reshape(-1)
        if signs.shape != (6,) or not np.all(np.isin(signs, (-1.0, 0.0, 1.0))):
            raise FixtureError(f"signs: expected 6 values from -1, 0, +1, got {self.signs!r}")
        normals = np.array(self.halfspace_normals, dtype=float).reshape(-1, 6)
        offsets = np.array(self.halfspace_offsets, dtype=float).reshape(-1)
        if (
            len(normals) != len(offsets)
            or not np.all(np.isfinite(normals))
            or not np.all(np.isfinite(offsets))
        ):
            raise FixtureError("halfspaces: expected as many finite offsets as finite 6-vector normals")
        for name, array in (
            ("bias", bias),
            ("signs", signs),
            ("halfspace_normals", normals),
            ("halfspace_offsets", offsets),
        ):
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    def contains_many(self, x: np.ndarray) -> np.ndarray:
        """Membership of (N, 6) points, (N,) booleans."""
        inside = np.ones(len(x), dtype=bool)
        for axis in np.flatnonzero(self.signs):
            inside &= (x[:, axis] > 0.0) if self.signs[axis] > 0 else (x[:, axis] <= 0.0)
        if len(self.halfspace_offsets):
            inside &= np.all(x @ self.halfspace_normals.T <= self.halfspace_offsets, axis=1)
        return inside

    def contains(self, x: np.ndarray) -> bool:
        return bool(self.contains_many(x[None, :])[0])


def _check_passive(matrix: np.ndarray, what: str) -> None:
    # x^T K x <= 0 for every x (a spring that only stores energy it was given) iff the
    # symmetric part is negative semi-definite; likewise B for dissipation.
    largest = float(np.linalg.eigvalsh(0.5 * (matrix + matrix.T)).max())
    if largest > 1e-12:
        raise ActiveGainError(
            f"{what}: symmetric part has eigenvalue {largest:.6g} > 0 and would inject energy; "
            "set allow_active to accept it"
        )


class RegionFixture(Fixture):
    """Slide 106: compute q, v, theta, omega_o as in slide 104, pick the first region that
    contains [q; theta] (no region: zero wrench), then [h; phi] = K_i [q; theta] +
    B_i [v; omega_o] + [g_i; tau_i], f = R_c h, tau = R_o phi. With diagonal K_i, B_i over the 64
    sign orthants it is the per-axis fixture of slide 104.
    """

    def __init__(
        self,
        name: str,
        regions: list[Region],
        *,
        position_rotation: np.ndarray = _IDENTITY,
        position_origin: object = (0.0, 0.0, 0.0),
        orientation_rotation: np.ndarray = _IDENTITY,
        timeout_cycles: int | None = None,
        allow_active: bool = False,
    ) -> None:
        super().__init__(name, timeout_cycles)
        if not regions:
            raise FixtureError("regions: expected at least one region")
        self.regions = tuple(regions)
        if not allow_active:
            for index, region in enumerate(self.regions):
                _check_passive(region.stiffness, f"regions[{index}].stiffness")
                _check_passive(region.damping, f"regions[{index}].damping")
        self.world_R_position = check_rotation(position_rotation, "position_frame.rotation")
        self.world_p_position = as_vector3(position_origin, "position_frame.translation")
        self.world_R_orientation = check_rotation(orientation_rotation, "orientation_frame.rotation")

    def local_state(
        self, position: np.ndarray, rotation: np.ndarray, velocity: np.ndarray, angular_velocity: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """x = [q; theta] and x_dot = [v; omega_o] in the fixture's frames."""
        Rc, Ro = self.world_R_position, self.world_R_orientation
        x = np.concatenate((Rc.T @ (position - self.world_p_position), pin.log3(Ro.T @ rotation)))
        rate = np.concatenate((Rc.T @ velocity, Ro.T @ angular_velocity))
        return x, rate

    def region_index(self, x: np.ndarray) -> int:
        """Index of the first region containing x, or -1."""
        for index, region in enumerate(self.regions):
            if region.contains(x):
                return index
        return -1

    def _wrench(
        self, position: np.ndarray, rotation: np.ndarray, velocity: np.ndarray, angular_velocity: np.ndarray
    ) -> np.ndarray:
        x, rate = self.local_state(position, rotation, velocity, angular_velocity)
        index = self.region_index(x)
        if index < 0:
            return np.zeros(6)
        region = self.regions[index]
        local = region.stiffness @ x + region.damping @ rate + region.bias
        return np.concatenate((self.world_R_position @ local[:3], self.world_R_orientation @ local[3:]))

    def _wrench_many(
        self,
        positions: np.ndarray,
        rotations: np.ndarray,
        velocities: np.ndarray,
        angular_velocities: np.ndarray,
    ) -> np.ndarray:
        Rc, Ro = self.world_R_position, self.world_R_orientation
        x = np.concatenate(
            ((positions - self.world_p_position) @ Rc, log3_many(np.matmul(Ro.T, rotations))), axis=1
        )
        rate = np.concatenate((velocities @ Rc, angular_velocities @ Ro), axis=1)
        local = np.zeros_like(x)
        unassigned = np.ones(len(x), dtype=bool)
        for region in self.regions:
            members = unassigned & region.contains_many(x)
            local[members] = x[members] @ region.stiffness.T + rate[members] @ region.damping.T + region.bias
            unassigned &= ~members
        return np.concatenate((local[:, :3] @ Rc.T, local[:, 3:] @ Ro.T), axis=1)
