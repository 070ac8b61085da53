"""A peelable membrane: an extensible strip grasped by the tool tip, attached to a substrate
(seed slides 95-97), peeled by Kendall's energy balance (Kendall 1975, docs/tissue.md).

The detached flap runs from the peel front to the tip, at distance l; its natural length is
L = L0 + u (L0 the initial free length, u the peeled length) and its strain eps = l / L - 1.
The tension follows a toe - linear - failure law in strain (fibrous tissue, slide 95), so the
flap's stiffness dT/dl = (dT/deps) / L falls as it lengthens; at L0 it is the law in stretch
s = l - L0 the parameters give (eps_toe = s_toe / L0, b_eps = b L0, E_eps = E L0):
    T = 0                                              eps <= 0 (slack)
    T = T_toe (e^(b_eps eps) - 1) / (e^(b_eps eps_toe) - 1)   0 < eps < eps_toe (recruitment)
    T = T_toe + E_eps (eps - eps_toe)                  eps >= eps_toe (C1 at eps_toe)
with W(eps) = integral_0^eps T de (N: strain energy per unit natural length) in closed form.

The peel angle theta is between the flap and the bare substrate behind the front: with e the
unit vector from the front to the tip and d the front's path tangent (the way it advances),
cos theta = -e . d (0: pulled along the substrate, 90 degrees: lifted, 180: folded back). For a
fixed tip, the energy released per unit of peeled length (the energy release rate times the
width w) is
    G w = -dPi/du = T (1 + eps - cos theta) - W(eps),    Pi = L W(eps),
and the front advances only while G w > G_c w, at du/dt = (G w - G_c w) / eta (eta:
`peel_viscosity`, N s/m), a backward-Euler step (`_advance`: an explicit one overshoots
G = G_c for a stiff flap). The inextensible limit (eps -> 0) is Rivlin's and Kendall's threshold
T* = G_c w / (1 - cos theta): a lift at 90 degrees needs T = G_c w, and a pull along the
substrate never peels. An extensible flap lies below that threshold, by its eps and W terms:
at 0 degrees G w = T eps - W(eps), which reaches G_c w at a finite tension that may lie above
the tensile strength (the flap tears first) or below it (a soft flap peels even so).
G_c w is anisotropic, as the strip experiment (slide 96) shows:
    G_c w = (A_soft + (A_hard - A_soft) sin^2 phi) f(u),
phi the angle between the pull in the substrate plane and the soft direction (a pull straight
up takes A_hard), f(u) the adhesion field along the path (`sims.adhesion_field`: 1 when
uniform). The adhesion keys are G_c w, in N.
Each advance du creates G_c w du of new surface (`surface_energy`) and dissipates
(G w - G_c w) du, so the surface energy never exceeds the work done on the flap. T above the
tensile strength tears the flap (the harm to avoid): one tear event, and it pulls no more. The
front follows a line or a circle (capsulorhexis, slide 97). Forces in N, lengths in m.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sims.adhesion_field import AdhesionField
from sims.errors import SimError
from sims.membrane_law import MembraneParams, StrainLaw
from sims.tissue import Tissue, Vec3

__all__ = ["FrontPath", "MembraneParams", "PeelState", "PeelableMembrane", "StrainLaw"]

_NO_FORCE = (0.0, 0.0, 0.0)
SOLVE_ITERATIONS = 60  # of the front's implicit step (regula falsi converges in a few)
SOLVE_TOLERANCE = 1e-9  # of the step, relative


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

    def tangent_floats(self, u: float) -> tuple[float, float, float]:
        """The unit direction the front advances in after peeling u metres."""
        if self.center is None:
            return self._direction_floats
        angle = self._start_angle + u / self.radius
        return (-math.sin(angle), math.cos(angle), 0.0)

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
    flap tension (N), tears so far, peel angle (rad; NaN before the flap has a direction)."""

    peeled_length: float
    peeled_area: float
    tension: float
    tears: float
    peel_angle: float


class PeelableMembrane(Tissue):
    """The flap and its peel front; `force_at` (or `force_on_tool`) advances them by one step.
    `surface_energy` (J): the G_c w du of every advance; `dissipated_energy` (J): the
    (G w - G_c w) du of every advance (the front's viscosity); `elastic_energy` (J): L W(eps) now;
    `peel_angle` (rad) and `energy_release` (G w, N) at the last step."""

    record = "peel"
    labels = ("peeled length [m]", "peeled area [m^2]", "tension [N]", "tears", "peel angle [rad]")
    # G_c w read along the front's heading (its material direction) instead of the pull: a
    # front that steers (sims/membrane_steer.py); a line or circle reads it along the pull
    adhesion_along_heading = False

    def __init__(
        self, params: MembraneParams, path: FrontPath, grasp: np.ndarray, field: AdhesionField | None = None
    ) -> None:
        self.params = params
        self.path = path
        self.field = field
        self.peeled_length = 0.0
        self._place(0.0)
        self.free_length = float(np.linalg.norm(np.asarray(grasp, dtype=float) - self.front))
        self.law = params.strain_law(self.free_length)
        soft = np.asarray(params.soft_direction, dtype=float)
        self._soft = soft / np.linalg.norm(soft)
        self._soft_floats = tuple(self._soft.tolist())
        self._hard, self._soft_adhesion = params.adhesion_hard, params.adhesion_soft  # G_c w, N
        # px, py, pz (front to tip), distance, strain, tension: the last `_balance`'s, at the
        # front's place once the step is taken (what `_pull` needs, not computed twice)
        self._last = (0.0,) * 6
        self.tension = 0.0
        self.strain = 0.0
        self.peel_angle = math.nan
        self.energy_release = 0.0
        self.surface_energy = 0.0
        self.dissipated_energy = 0.0
        self.torn = False
        self.tear_events = 0
        self.peak_tension = 0.0  # N, the largest tension the flap held
        self.tear_tension = 0.0  # N, the tension that tore it

    @property
    def peeled_area(self) -> float:
        return self.peeled_length * self.params.width

    @property
    def natural_length(self) -> float:
        """L = L0 + u (m)."""
        return self.free_length + self.peeled_length

    @property
    def elastic_energy(self) -> float:
        """L W(eps) (J): the energy the flap stores."""
        return 0.0 if self.torn else self.natural_length * self.law.energy(self.strain)

    @property
    def faults(self) -> int:
        return self.tear_events

    def state(self) -> PeelState:
        return PeelState(
            self.peeled_length, self.peeled_area, self.tension, self.tear_events, self.peel_angle
        )

    def fault_text(self) -> str:
        return (
            f"membrane torn at {self.tear_tension * 1e3:.3f} mN"
            f" (tensile strength {self.params.tensile_strength * 1e3:.2f} mN)"
        )

    def summary(self) -> dict[str, float]:
        return {"tears": self.tear_events, "peeled_length_m": self.peeled_length}

    def adhesion(self, pull: np.ndarray) -> float:
        """G_c w (N) at the front now, for a pull along `pull` (world)."""
        px, py = float(pull[0]), float(pull[1])
        return self._adhesion(px, py, self.peeled_length)

    def _adhesion(self, px: float, py: float, u: float) -> float:
        """G_c w (N) at peeled length u for a pull (px, py) in the substrate plane."""
        return self._critical(px, py, 1.0 if self.field is None else self.field.factor(u))

    def _critical(self, px: float, py: float, field: float) -> float:
        """`_adhesion` with the field's factor f(u) given."""
        hard, soft = self._hard, self._soft_adhesion
        norm = math.sqrt(px * px + py * py)
        if norm == 0.0 or hard == soft:
            return (hard if norm == 0.0 else soft) * field
        sx, sy, _ = self._soft_floats
        cos_phi = (px * sx + py * sy) / norm
        return (soft + (hard - soft) * (1.0 - cos_phi * cos_phi)) * field

    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        """The flap's world force (N) on the tool tip at `tip` (m), after the front's step of dt
        (the step is implicit: the force, the tension and the tear test are those at the front's
        new place). The tension depends on the strain only, so the velocity is unused."""
        if self.torn:
            self.tension = 0.0
            return _NO_FORCE
        u = self.peeled_length
        if u != self._place_u:  # set from outside (tests place the front)
            self._place(u)
        release, critical = self._balance(tip, u, self._front, self._tangent, self._factor)
        if release > critical:
            advance, release, critical = self._advance(tip, release, critical, dt)
            self.surface_energy += critical * advance
            self.dissipated_energy += (release - critical) * advance
            self.peeled_length += advance
            self._place(self.peeled_length)
        self.energy_release = release
        return self._pull()

    def _place(self, u: float) -> None:
        """The front's point, its path's tangent and the adhesion field's factor at peeled
        length u: what every step's first balance and the pull read, kept until the front moves."""
        self._place_u = u
        self._front = self.path.at_floats(u)
        self._tangent = self.path.tangent_floats(u)
        self._factor = 1.0 if self.field is None else self.field.factor(u)

    def _pull(self) -> Vec3:
        """The flap's force on the tip from the front where it is (the last balance's geometry:
        `_advance` ends at the front's new place); a tension past the tensile strength tears it."""
        px, py, pz, distance, strain, tension = self._last
        if tension > self.params.tensile_strength:
            self.torn = True
            self.tear_events += 1
            self.tear_tension = tension
            self.tension = 0.0
            return _NO_FORCE
        self.tension, self.strain = tension, strain
        self.peak_tension = max(self.peak_tension, tension)
        if distance == 0.0:
            return _NO_FORCE
        dx, dy, dz = self._tangent
        cos_theta = -(px * dx + py * dy + pz * dz) / distance
        self.peel_angle = math.acos(max(-1.0, min(1.0, cos_theta)))
        k = -tension / distance  # the flap pulls the tip back toward the front
        return (k * px, k * py, k * pz)

    def _advance(self, tip: Vec3, release: float, critical: float, dt: float) -> tuple[float, float, float]:
        """The front's step du, backward Euler: du = (G w - G_c w) dt / eta at u + du, with
        (G w, G_c w) there. Under a still tip G w falls as the front advances, so the explicit
        step bounds du; taken as it is, it overshot G = G_c for a stiff flap (100 x past it in
        one step, and 9.5 x the work done created as surface in a slow lift). Solved by
        regula falsi (Illinois); one evaluation when the explicit step already holds."""
        rate, u = dt / self.params.peel_viscosity, self.peeled_length
        hi = (release - critical) * rate
        g_hi, c_hi = self._balance_at(tip, u + hi)
        r_hi = hi - max(g_hi - c_hi, 0.0) * rate
        if r_hi <= SOLVE_TOLERANCE * hi:  # G barely moved over the step (or rose)
            return hi, g_hi, c_hi
        lo, r_lo, side = 0.0, -hi, 0
        step, g, c = hi, g_hi, c_hi
        for _ in range(SOLVE_ITERATIONS):
            step = hi - r_hi * (hi - lo) / (r_hi - r_lo)
            g, c = self._balance_at(tip, u + step)
            residual = step - max(g - c, 0.0) * rate
            if abs(residual) <= SOLVE_TOLERANCE * (release - critical) * rate:
                break
            if residual > 0.0:
                hi, r_hi = step, residual
                r_lo = r_lo / 2.0 if side > 0 else r_lo
                side = 1
            else:
                lo, r_lo = step, residual
                r_hi = r_hi / 2.0 if side < 0 else r_hi
                side = -1
        return step, max(g, c), c

    def _balance_at(self, tip: Vec3, u: float) -> tuple[float, float]:
        """(G w, G_c w) (N) for the tip held where it is and the front at peeled length u."""
        path = self.path
        factor = 1.0 if self.field is None else self.field.factor(u)
        return self._balance(tip, u, path.at_floats(u), path.tangent_floats(u), factor)

    def _balance(self, tip: Vec3, u: float, front: Vec3, tangent: Vec3, factor: float) -> tuple[float, float]:
        """`_balance_at` with the front's point, tangent and adhesion factor at u given."""
        fx, fy, fz = front
        px, py, pz = tip[0] - fx, tip[1] - fy, tip[2] - fz
        distance = math.sqrt(px * px + py * py + pz * pz)
        dx, dy, dz = tangent
        # G_c w along the pull in the substrate plane; a steering front reads it along its heading
        ax, ay = (dx, dy) if self.adhesion_along_heading else (px, py)
        critical = self._critical(ax, ay, factor)
        strain = distance / (self.free_length + u) - 1.0
        tension, energy = self.law.tension_and_energy(strain)
        self._last = (px, py, pz, distance, strain, tension)
        if tension <= 0.0 or distance == 0.0:
            return 0.0, critical
        cos_theta = -(px * dx + py * dy + pz * dz) / distance
        return tension * (1.0 + strain - cos_theta) - energy, critical

    @property
    def front(self) -> np.ndarray:
        return np.array(self._front)

    @front.setter
    def front(self, value: np.ndarray) -> None:
        """Place the front (at the path's point of `peeled_length`, set before it)."""
        self._front = tuple(np.asarray(value, dtype=float).tolist())
        self._place_u = math.nan  # the next step reads the tangent and the field there
