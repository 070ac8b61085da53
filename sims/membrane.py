"""A peelable membrane: a flap grasped by the tool tip, attached to a substrate (seed slides 95-97).

The detached flap is a string from the peel front to the tip, of natural length L (the peeled
length plus the initial free length). Its stretch s = |tip - front| - L sets the tension by a
toe - linear - failure law (fibrous tissue, slide 95):
    T = 0                                    s <= 0 (slack)
    T = T_toe (e^(b s) - 1) / (e^(b s_toe) - 1)   0 < s < s_toe (fibre recruitment)
    T = T_toe + E (s - s_toe)                s >= s_toe, E = the toe's slope at s_toe (C1)
When T exceeds the local adhesion strength A the front advances along its path at
du/dt = (T - A) / viscosity (peeling, the intended outcome). When T exceeds the tensile strength
the flap tears (the harm to avoid): one tear event, and the flap pulls no more.
Adhesion may be anisotropic: A = A_soft + (A_hard - A_soft) sin^2(phi), phi the angle between the
pull (in the substrate plane) and the soft direction (the strip experiment, slide 96). The front
follows a line or a circle (capsulorhexis, slide 97). Forces in N, lengths in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from core.checks import bounded, check_bounds
from sims.errors import SimError
from sims.tissue import Tissue, Vec3

_NO_FORCE = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class MembraneParams:
    toe_tension: float = bounded(0.002, low=0.0, strict=True, unit="N")  # at the end of the toe
    toe_stretch: float = bounded(0.0005, low=0.0, strict=True, unit="m")
    toe_curvature: float = bounded(8000.0, low=0.0, strict=True, unit="1/m")
    adhesion_hard: float = bounded(0.004, low=0.0, strict=True, unit="N")
    # lower than hard for an anisotropic membrane
    adhesion_soft: float = bounded(0.004, low=0.0, strict=True, unit="N")
    soft_direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    tensile_strength: float = bounded(0.009, low=0.0, strict=True, unit="N")
    # 1 mN over the adhesion peels 1 mm/s
    peel_viscosity: float = bounded(1.0, low=0.0, strict=True, unit="N s/m")
    width: float = bounded(0.002, low=0.0, strict=True, unit="m")  # for the peeled area

    def __post_init__(self) -> None:
        names = (
            "toe_tension",
            "toe_stretch",
            "toe_curvature",
            "adhesion_hard",
            "adhesion_soft",
            "tensile_strength",
            "peel_viscosity",
            "width",
        )
        check_bounds(self, "tissue", names, error=SimError)
        if self.tensile_strength <= max(self.adhesion_hard, self.adhesion_soft):
            raise SimError(
                "tissue.tensile_strength: expected above the adhesion strengths, or it could never peel"
            )

    @cached_property  # the tension law runs every physics step: its constants are kept
    def linear_modulus(self) -> float:
        """E (N/m), the slope of the linear region, equal to the toe's slope at s_toe."""
        b, s = self.toe_curvature, self.toe_stretch
        return self.toe_tension * b * math.exp(b * s) / (math.exp(b * s) - 1.0)

    def stiffness_at(self, tension: float) -> float:
        """dT/ds (N/m) at `tension`: the toe's slope, at most E, the linear region's."""
        if tension >= self.toe_tension:
            return self.linear_modulus
        b = self.toe_curvature
        return b * (tension + self.toe_tension / self._toe_span)

    def damping_at(self, tension: float) -> float:
        """The tension law has no rate term (N s/m)."""
        return 0.0

    def tension(self, stretch: float) -> float:
        if stretch <= 0.0:
            return 0.0
        b, s_toe, t_toe = self.toe_curvature, self.toe_stretch, self.toe_tension
        if stretch < s_toe:
            return t_toe * math.expm1(b * stretch) / self._toe_span
        return t_toe + self.linear_modulus * (stretch - s_toe)

    @cached_property
    def _toe_span(self) -> float:
        return math.expm1(self.toe_curvature * self.toe_stretch)

    def stretch_for(self, tension: float) -> float:
        """Inverse of `tension` (for force-controlled protocols)."""
        if tension <= 0.0:
            return 0.0
        if tension < self.toe_tension:
            b = self.toe_curvature
            return math.log1p(tension / self.toe_tension * math.expm1(b * self.toe_stretch)) / b
        return self.toe_stretch + (tension - self.toe_tension) / self.linear_modulus


class FrontPath:
    """Where the peel front is after peeling u metres: along a line or around a circle."""

    def __init__(
        self, start: np.ndarray, direction: np.ndarray | None = None, center: np.ndarray | None = None
    ) -> None:
        self.start = np.asarray(start, dtype=float)
        self._start_floats = tuple(self.start.tolist())
        if (direction is None) == (center is None):
            raise SimError("tissue.path: expected either a line direction or a circle center")
        if direction is not None:
            direction = np.asarray(direction, dtype=float)
            self.direction = direction / np.linalg.norm(direction)
            self._direction_floats = tuple(self.direction.tolist())
            self.center = None
        else:
            self.center = np.asarray(center, dtype=float)
            self.radius = float(np.linalg.norm(self.start - self.center))
            if self.radius <= 0:
                raise SimError("tissue.path.center: expected a point away from the front's start")
            self._start_angle = math.atan2(*(self.start - self.center)[1::-1])
            self._center_floats = tuple(self.center.tolist())

    def at(self, u: float) -> np.ndarray:
        return np.array(self.at_floats(u))

    def at_floats(self, u: float) -> tuple[float, float, float]:
        """`at(u)` as floats (the membrane's per-step path)."""
        if self.center is None:
            (sx, sy, sz), (dx, dy, dz) = self._start_floats, self._direction_floats
            return (sx + u * dx, sy + u * dy, sz + u * dz)
        angle = self._start_angle + u / self.radius  # counter-clockwise seen from +z
        cx, cy, _ = self._center_floats
        return (cx + self.radius * math.cos(angle), cy + self.radius * math.sin(angle), self._start_floats[2])


class PeelState(NamedTuple):
    """A membrane's record (channel `tissue/peel`): peeled length (m), peeled area (m^2),
    flap tension (N), tears so far."""

    peeled_length: float
    peeled_area: float
    tension: float
    tears: float


class PeelableMembrane(Tissue):
    """The flap and its peel front; `force_at` (or `force_on_tool`) advances them by one step."""

    channel = "tissue/peel"
    labels = ("peeled length [m]", "peeled area [m^2]", "tension [N]", "tears")

    def __init__(self, params: MembraneParams, path: FrontPath, grasp: np.ndarray) -> None:
        self.params = params
        self.path = path
        self.peeled_length = 0.0
        self.front = path.at(0.0)
        self.free_length = float(np.linalg.norm(np.asarray(grasp, dtype=float) - self.front))
        soft = np.asarray(params.soft_direction, dtype=float)
        self._soft = soft / np.linalg.norm(soft)
        self._soft_floats = tuple(self._soft.tolist())
        self.tension = 0.0
        self.torn = False
        self.tear_events = 0
        self.peak_tension = 0.0  # N, the largest tension the flap held
        self.tear_tension = 0.0  # N, the tension that tore it

    @property
    def peeled_area(self) -> float:
        return self.peeled_length * self.params.width

    @property
    def faults(self) -> int:
        return self.tear_events

    def state(self) -> PeelState:
        return PeelState(self.peeled_length, self.peeled_area, self.tension, self.tear_events)

    def fault_text(self) -> str:
        return (
            f"membrane torn at {self.tear_tension * 1e3:.3f} mN"
            f" (tensile strength {self.params.tensile_strength * 1e3:.2f} mN)"
        )

    def summary(self) -> dict[str, float]:
        return {"tears": self.tear_events, "peeled_length_m": self.peeled_length}

    def adhesion(self, pull: np.ndarray) -> float:
        px, py = float(pull[0]), float(pull[1])
        return self._adhesion(px, py)

    def _adhesion(self, px: float, py: float) -> float:
        p = self.params
        norm = math.sqrt(px * px + py * py)
        if norm == 0.0 or p.adhesion_hard == p.adhesion_soft:
            return p.adhesion_hard if norm == 0.0 else p.adhesion_soft
        sx, sy, _ = self._soft_floats
        cos_phi = (px * sx + py * sy) / norm
        return p.adhesion_soft + (p.adhesion_hard - p.adhesion_soft) * (1.0 - cos_phi * cos_phi)

    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        """The flap's world force (N) on the tool tip at `tip` (m); advances the front by dt.
        The tension depends on the stretch only, so the velocity is unused."""
        if self.torn:
            self.tension = 0.0
            return _NO_FORCE
        tx, ty, tz = tip
        fx, fy, fz = self._front
        px, py, pz = tx - fx, ty - fy, tz - fz
        distance = math.sqrt(px * px + py * py + pz * pz)
        stretch = distance - (self.free_length + self.peeled_length)
        tension = self.params.tension(stretch)
        if tension > self.params.tensile_strength:
            self.torn = True
            self.tear_events += 1
            self.tear_tension = tension
            self.tension = 0.0
            return _NO_FORCE
        self.tension = tension
        self.peak_tension = max(self.peak_tension, tension)
        excess = tension - self._adhesion(px, py)
        if excess > 0.0:
            self.peeled_length += excess / self.params.peel_viscosity * dt
            self._front = self.path.at_floats(self.peeled_length)
        if distance == 0.0:
            return _NO_FORCE
        k = -tension / distance  # the flap pulls the tip back toward the front
        return (k * px, k * py, k * pz)

    @property
    def front(self) -> np.ndarray:
        return np.array(self._front)

    @front.setter
    def front(self, value: np.ndarray) -> None:
        self._front = tuple(np.asarray(value, dtype=float).tolist())
