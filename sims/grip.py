"""The grip of a hand holding a free instrument (freehand mode, docs/freehand.md): what the
operator's hand model (sims/operator.py, a force at the handle) does not give.

- Orientation: a precision (pen) grip holds the tool's orientation with a rotational impedance,
  tau = -K theta - B omega (world frame), theta the rotation vector of R R0^T from the
  orientation R0 the hand took the tool in, omega the tool's angular velocity.
- Weight: a person holding a tool carries its weight by anticipation (the load force is planned,
  not corrected after a sag): `weight_support` of it is added, upward, at the tool's centre of
  mass; the rest sags the hand's spring by (1 - weight_support) m g / k.

Both are sampled: the torque is computed from the state before each physics step, so the loop
is a mass against a sampled spring and damper, stable (semi-implicit Euler, Jury's test) iff
B T / I < 2 and K T^2 / I + 2 B T / I < 4; `sampled_margin` gives its gain margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from core.checks import bounded, check_bounds
from sims.errors import SimError

Quaternion = tuple[float, float, float, float]


@dataclass(frozen=True)
class GripParams:
    """rotational_stiffness (N m/rad) and rotational_damping (N m s/rad) of the grip about the
    grip point, weight_support: the fraction of the tool's weight the hand carries by
    anticipation (docs/freehand.md: two finger pads of about 300 N/m and 3 N s/m, 20 mm apart
    along the handle, give k d^2 / 2)."""

    rotational_stiffness: float = bounded(0.06, low=0.0, high=10.0, unit="N m/rad")
    rotational_damping: float = bounded(6e-4, low=0.0, high=1.0, unit="N m s/rad")
    weight_support: float = bounded(1.0, low=0.0, high=1.0)

    def __post_init__(self) -> None:
        check_bounds(self, "freehand.grip", error=SimError)


def sampled_margin(stiffness: float, damping: float, inertia: float, period: float) -> float:
    """The gain margin of a mass `inertia` (kg or kg m^2) held by a spring (N/m or N m/rad) and
    damper (N s/m or N m s/rad) sampled every `period` (s): the factor by which both gains may
    grow before the loop goes unstable, from Jury's test of semi-implicit Euler,
    a = K T^2 / I, b = B T / I: stable iff b < 2 and a + 2 b < 4 (inf without gains)."""
    a, b = stiffness * period * period / inertia, damping * period / inertia
    if a + b == 0.0:
        return math.inf
    return min(4.0 / (a + 2.0 * b), 2.0 / b if b else math.inf)


def rotation_error(q: Quaternion, reference: Quaternion) -> tuple[float, float, float]:
    """The rotation vector (rad, world) of R R0^T, R of `q`, R0 of `reference` (xyzw), the
    shorter way round. Floats: it runs at every physics step (`rotation_error_reference` is
    its numpy twin)."""
    x, y, z, w = q
    a, b, c, d = reference
    # q * conj(r): the rotation taking the reference to q, in the world frame
    ex = -w * a + x * d - y * c + z * b
    ey = -w * b + y * d - z * a + x * c
    ez = -w * c + z * d - x * b + y * a
    ew = w * d + x * a + y * b + z * c
    if ew < 0.0:
        ex, ey, ez, ew = -ex, -ey, -ez, -ew
    norm = math.sqrt(ex * ex + ey * ey + ez * ez)
    if norm < 1e-300:
        return (0.0, 0.0, 0.0)
    scale = 2.0 * math.atan2(norm, ew) / norm
    return (ex * scale, ey * scale, ez * scale)


def rotation_error_reference(q: Quaternion, reference: Quaternion):
    """`rotation_error` with scipy: the rotation vector of R R0^T (a readable twin for tests)."""
    from scipy.spatial.transform import Rotation

    return (Rotation.from_quat(q) * Rotation.from_quat(reference).inv()).as_rotvec()


class Grip:
    """The grip's torque on the tool (N m, world) from its orientation and angular velocity, and
    the weight it carries (N, upward) of a tool of `mass` kg, held at the orientation `held`."""

    def __init__(self, params: GripParams, mass: float, gravity: float, held: Quaternion) -> None:
        if not (math.isfinite(mass) and mass > 0.0):
            raise SimError(f"grip: expected a tool mass > 0 kg, got {mass!r}")
        self.params = params
        self.held = tuple(float(v) for v in held)
        self.support = params.weight_support * mass * gravity  # N, upward
        self._k, self._b = params.rotational_stiffness, params.rotational_damping

    def torque(self, q: Quaternion, omega: tuple[float, float, float]) -> tuple[float, float, float]:
        """tau = -K theta - B omega (N m, world)."""
        tx, ty, tz = rotation_error(q, self.held)
        wx, wy, wz = omega
        k, b = self._k, self._b
        return (-k * tx - b * wx, -k * ty - b * wy, -k * tz - b * wz)
