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
    D(psi) = a cos(psi - beta) - b sin^2(psi - sigma) = p . d - k (d x s_p)^2,
    a = T |e_p| (p = T e_p, e_p the in-plane part of e, at angle beta), b = k |s_p|^2,
    k = (A_hard - A_soft) f (s_p the soft direction's in-plane part, at angle sigma);
the heading that maximises it is the one along which the advance law du/dt = (G - G_c) w / eta
runs fastest (a kinetic criterion, consistent with the advance law; docs/tissue.md compares it
with the ratio G / G_c). D and its slopes are computed from the dot and cross products of d with
p and s_p, exactly 0 where they are collinear (no rounding picks a side).

**It runs into attached membrane.** The heading stays within MAX_TURN_FROM_START (90 degrees) of
the initial heading: the front's progress along the initial heading never reverses, so it never
runs back over its bare patch (the flap's, behind the start) and, with the curvature bound below,
a U-turn's two legs are at least w apart (the band does not re-cross itself). Each step at which
the bound cuts the turn is counted (`steer_limited` in the session summary): never silent. A full
capsulorhexis (a heading through 360 degrees) is therefore not modelled.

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

__all__ = [
    "MAX_TURN_FROM_START",
    "STEER_LABELS",
    "SteerPath",
    "SteeringMembrane",
    "driving_force",
    "driving_slopes",
    "steer_heading",
]

HORIZONTAL = 1e-9  # |dz| of a unit heading that counts as in the substrate plane
FLAT = 1e-12  # a heading slope below this fraction of D's scale is rounding: zero
MAX_TURN_FROM_START = math.pi / 2  # rad: the heading stays within this of the initial heading
Vec2 = tuple[float, float]
STEER_LABELS = ("front x [m]", "front y [m]", "front z [m]", "front heading [rad]")


def driving_force(psi: float, pull: Vec2, soft: Vec2, excess: float) -> float:
    """D(psi) (N) = p . d - k (d x s)^2: `pull` p = T e_p (N), `soft` s the soft direction's
    in-plane part (unit or shorter), `excess` k = (A_hard - A_soft) f (N), d = (cos psi, sin psi).
    With |s| = |s_p|, (d x s)^2 = |s_p|^2 sin^2(psi - sigma): the module's D."""
    dx, dy = math.cos(psi), math.sin(psi)
    cross = dx * soft[1] - dy * soft[0]
    return dx * pull[0] + dy * pull[1] - excess * cross * cross


def driving_slopes(psi: float, pull: Vec2, soft: Vec2, excess: float) -> tuple[float, float]:
    """(D', D'') (N/rad, N/rad^2) of `driving_force` at psi, from the dot and cross products of
    d with the pull and the soft direction (exactly 0 where they are collinear, where the
    angles' sines would round to 1e-16): D' = p . d' + 2 k (d x s)(d . s), d' = dd/dpsi;
    D'' = -p . d - 2 k ((d . s)^2 - (d x s)^2)."""
    dx, dy = math.cos(psi), math.sin(psi)
    cross, dot = dx * soft[1] - dy * soft[0], dx * soft[0] + dy * soft[1]
    slope = dx * pull[1] - dy * pull[0] + 2.0 * excess * cross * dot
    curvature = -(dx * pull[0] + dy * pull[1]) - 2.0 * excess * (dot * dot - cross * cross)
    return slope, curvature


def steer_heading(psi: float, pull: Vec2, soft: Vec2, excess: float, max_turn: float) -> float:
    """The heading (rad) after one step: psi turned toward the nearest maximum of
    `driving_force` by at most `max_turn` (rad, >= 0). A slope within rounding of zero
    (|D'| <= FLAT (|p| + |k| |s|^2)) is zero: a front at an extremum stays, so a pull exactly
    along or against d keeps d (at a minimum, D'' > 0: the front waits for a perturbation)."""
    slope, curvature = driving_slopes(psi, pull, soft, excess)
    scale = math.hypot(pull[0], pull[1]) + abs(excess) * (soft[0] * soft[0] + soft[1] * soft[1])
    if abs(slope) <= FLAT * scale:
        return psi
    # Newton's step to the maximum; where D is not concave, climb at the full rate
    turn = -slope / curvature if curvature < 0.0 else math.copysign(max_turn, slope)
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
    adhesion_along_heading = True  # the balance's G_c w along the heading, not the pull

    def __init__(
        self, params: MembraneParams, path: SteerPath, grasp: np.ndarray, field: AdhesionField | None = None
    ) -> None:
        own = SteerPath(path.start, path.direction)  # the spec's path is a template: state is ours
        super().__init__(params, own, grasp, field)
        self._soft_in_plane = (float(self._soft[0]), float(self._soft[1]))  # s_p, |s_p| <= 1
        self._start_heading = own.heading
        self._max_turn_per_m = 2.0 / params.width
        self.steer_limited = 0  # steps whose turn the MAX_TURN_FROM_START bound cut

    def state(self) -> tuple[float, ...]:
        return (*super().state(), *self._front, self.path.heading)

    def summary(self) -> dict[str, float]:
        """The line front's figures and `steer_limited`: the steps at which the heading's bound
        (within MAX_TURN_FROM_START of the initial heading) held the front off its bare patch."""
        return {**super().summary(), "steer_limited": self.steer_limited}

    def adhesion(self, pull: np.ndarray) -> float:
        """G_c w (N) at the front now: read along the heading d (whatever the pull)."""
        dx, dy, _ = self._tangent
        return self._critical(dx, dy, self._factor)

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
        """Turn the heading for an advance (m) and bound it within MAX_TURN_FROM_START of the
        initial heading (docs/tissue.md: past it the front would run back over bare substrate);
        then the record's peel angle is the flap's against the new heading."""
        px, py, _, distance, _, tension = self._last
        k = tension / distance if distance > 0.0 else 0.0
        excess = (self._hard - self._soft_adhesion) * self._factor
        path = self.path
        heading = steer_heading(
            path.heading, (k * px, k * py), self._soft_in_plane, excess, self._max_turn_per_m * advance
        )
        off = heading - self._start_heading
        if abs(off) > MAX_TURN_FROM_START:
            heading = self._start_heading + math.copysign(MAX_TURN_FROM_START, off)
            self.steer_limited += 1
        path.turn(self.peeled_length, heading)
        self._place(self.peeled_length)
        if distance > 0.0:
            dx, dy, _ = self._tangent
            cos_theta = -(px * dx + py * dy) / distance
            self.peel_angle = math.acos(max(-1.0, min(1.0, cos_theta)))
