"""A peel front that steers (seed slides 96-97: the strip guided toward least resistance, the
capsulorhexis tear that follows the pull): `path: {steer: [dx, dy, 0]}`, docs/tissue.md
"The steering front".

The front is a point q moving in the substrate plane (horizontal, through the front's start) with
a unit heading d = (cos psi, sin psi, 0). Over a physics step it advances du along d by the
membrane's law (sims/membrane.py: du/dt = (G w - G_c w) / eta, backward Euler), with
    G w   = T (1 + eps + e . d) - W(eps)          (cos theta = -e . d)
    G_c w = (A_soft + (A_hard - A_soft) sin^2 phi) f(u),   phi the angle between d and the
                                                           soft direction (its material axis)
so G_c now depends on the way the front runs, not on the pull (the line and circle fronts keep
the pull's phi). The heading's driving force, the d-dependent part of G w - G_c w, is
    D(psi) = a cos(psi - beta) - b sin^2(psi - sigma),
    a = T |e_p| (e_p the in-plane part of e, at angle beta), b = (A_hard - A_soft) f |s_p|^2
(s_p the soft direction's in-plane part, at angle sigma): the maximum energy release rate
criterion of fracture mechanics picks the heading that maximises it.

**The front turns; it cannot kink.** The front is a line of width w across the flap; to turn by
dpsi it must advance one edge by du + w dpsi / 2 and the other by du - w dpsi / 2, and neither
may retreat (a peeled membrane does not re-attach). So |dpsi| <= 2 du / w: the front's path has a
curvature of at most 2 / w, and a still front does not turn. Within that bound the heading climbs
D toward its nearest maximum (one Newton step, clipped; at full rate where D is not concave):
the criterion applied locally, as the front can reach it, rather than a jump to the global
maximum across a minimum of D (which the front could only reach by running through directions
of lower driving force). The turn is taken after the step's advance, at the front's new place:
the advance was along the old d, so the work balance (surface <= work) is the line front's.

Closed forms (the tests'): isotropic (b = 0), the heading turns to beta, the in-plane pull
(a pull straight along d goes straight). A pull across the soft axis (beta = sigma + 90 deg) with
a < 2 b: D' = cos x (a - 2 b sin x), x = psi - sigma, so psi settles at sigma + asin(a / (2 b)).
Lengths in m, forces in N, angles in rad.
"""

from __future__ import annotations

import math

import numpy as np

from sims.adhesion_field import AdhesionField
from sims.errors import SimError
from sims.membrane import MembraneParams, PeelableMembrane
from sims.tissue import Vec3

__all__ = ["STEER_LABELS", "SteerPath", "SteeringMembrane", "steer_heading"]

HORIZONTAL = 1e-9  # |dz| of a unit heading that counts as in the substrate plane
STEER_LABELS = ("front x [m]", "front y [m]", "front z [m]", "front heading [rad]")


def steer_heading(psi: float, a: float, beta: float, b: float, sigma: float, max_turn: float) -> float:
    """The heading (rad) after one step: psi turned toward the nearest maximum of
    D = a cos(psi - beta) - b sin^2(psi - sigma) by at most `max_turn` (rad, >= 0)."""
    slope = -a * math.sin(psi - beta) - b * math.sin(2.0 * (psi - sigma))
    curvature = -a * math.cos(psi - beta) - 2.0 * b * math.cos(2.0 * (psi - sigma))
    if curvature < 0.0:
        turn = -slope / curvature  # Newton's step to the maximum
    elif slope != 0.0:
        turn = math.copysign(max_turn, slope)  # not concave: climb at the full rate
    else:
        return psi  # a minimum or flat: a symmetric pull keeps a symmetric front
    return psi + max(-max_turn, min(max_turn, turn))


class SteerPath:
    """The front's path so far: a point it passed (at peeled length `u0`) and its heading since.
    `at_floats(u)` extends the heading's line from there (the step's trial places); `turn`
    commits the front where it is and sets a new heading. `start` and `direction` are the
    initial point and heading (as a line path's, for the scene and the substrate check);
    `center` is None (not a circle)."""

    center = None
    steers = True  # the scene draws the recorded front, not a path of u

    def __init__(self, start: np.ndarray, direction: np.ndarray) -> None:
        self.start = np.asarray(start, dtype=float)
        direction = np.asarray(direction, dtype=float)
        norm = float(np.linalg.norm(direction))
        if not norm > 0.0 or not math.isfinite(norm):
            raise SimError("tissue.path.steer: expected a non-zero heading")
        self.direction = direction / norm
        if abs(self.direction[2]) > HORIZONTAL:
            raise SimError("tissue.path.steer: expected a heading in the horizontal plane (dz = 0)")
        self.reset()

    def reset(self) -> None:
        """Back to the start and the initial heading (a new session's front)."""
        self._point = tuple(self.start.tolist())
        self._u0 = 0.0
        self.heading = math.atan2(self.direction[1], self.direction[0])
        self._tangent = (math.cos(self.heading), math.sin(self.heading), 0.0)

    def at(self, u: float) -> np.ndarray:
        return np.array(self.at_floats(u))

    def at_floats(self, u: float) -> tuple[float, float, float]:
        (x, y, z), (dx, dy, _), s = self._point, self._tangent, u - self._u0
        return (x + s * dx, y + s * dy, z)

    def tangent_floats(self, u: float) -> tuple[float, float, float]:
        return self._tangent

    def turn(self, u: float, heading: float) -> None:
        """Commit the front at peeled length u and run on at `heading` (rad, from +x)."""
        self._point = self.at_floats(u)
        self._u0 = u
        self.heading = heading
        self._tangent = (math.cos(heading), math.sin(heading), 0.0)


class SteeringMembrane(PeelableMembrane):
    """A `PeelableMembrane` whose front steers (module docstring). Its record `tissue/peel` adds
    the front's position (m) and heading (rad) to the line front's five columns."""

    labels = (*PeelableMembrane.labels, *STEER_LABELS)

    def __init__(
        self, params: MembraneParams, path: SteerPath, grasp: np.ndarray, field: AdhesionField | None = None
    ) -> None:
        own = SteerPath(path.start, path.direction)  # the spec's path is a template: state is ours
        super().__init__(params, own, grasp, field)
        self._sigma = math.atan2(self._soft[1], self._soft[0])
        self._in_plane = float(self._soft[0] ** 2 + self._soft[1] ** 2)  # |s_p|^2
        self._max_turn_per_m = 2.0 / params.width

    def state(self) -> tuple[float, ...]:
        return (*super().state(), *self._front, self.path.heading)

    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        """The line front's step (the advance along the heading), then the heading's turn for
        the length it advanced, from the flap's geometry at the front's new place."""
        before = self.peeled_length
        force = super().force_at(tip, tip_velocity, dt)
        advance = self.peeled_length - before
        if advance > 0.0 and not self.torn:
            self._steer(advance)
        return force

    def _steer(self, advance: float) -> None:
        px, py, _, distance, _, tension = self._last
        in_plane = math.sqrt(px * px + py * py)
        a = tension * in_plane / distance if distance > 0.0 else 0.0
        beta = math.atan2(py, px)
        b = (self._hard - self._soft_adhesion) * self._factor * self._in_plane
        path = self.path
        heading = steer_heading(path.heading, a, beta, b, self._sigma, self._max_turn_per_m * advance)
        path.turn(self.peeled_length, heading)
        self._place(self.peeled_length)

    def _balance(self, tip: Vec3, u: float, front: Vec3, tangent: Vec3, factor: float) -> tuple[float, float]:
        """The line front's balance with G_c w read along the heading d (the front's material
        direction), not along the pull."""
        fx, fy, fz = front
        px, py, pz = tip[0] - fx, tip[1] - fy, tip[2] - fz
        distance = math.sqrt(px * px + py * py + pz * pz)
        dx, dy, dz = tangent
        critical = self._critical(dx, dy, factor)
        strain = distance / (self.free_length + u) - 1.0
        tension, energy = self.law.tension_and_energy(strain)
        self._last = (px, py, pz, distance, strain, tension)
        if tension <= 0.0 or distance == 0.0:
            return 0.0, critical
        cos_theta = -(px * dx + py * dy + pz * dz) / distance
        return tension * (1.0 + strain - cos_theta) - energy, critical
