"""Global tip-force limiting with a virtual spring (seed slide 93), on the operator's intent.

    f_lim = f_max |i| / ||i||                         (per axis: the intent distributes the limit)
    f_lim = f_max sqrt((i^2 + i_0^2 / 3) / (||i||^2 + i_0^2))   (the same, with an intent floor i_0)
    x_dot_lim = x_dot (f_lim - |f_t|) / f_spring      (the virtual spring)

The law acts per axis, in the world frame, on the velocity the operator intends (the uForce
twist in cooperative mode, the mapped master velocity in teleoperation), with the filtered tip
force F_t (the force the tip exerts ON the tissue) and the reading H the filter's outlier gate
last rejected on that axis (`TipForceFilter.held`, 0 where none): the margin is taken from the
larger of |F_t| and |H|, every direction from F_t alone. The filtered force is an estimate: its error
has a standard deviation sigma (the filter's, about 0.1 mN at 1 kHz with a 0.25 mN sensor). The
true force may exceed f_max by the margin the safety layer allows (LIMIT_MARGIN, 10 %); where 4
sigma is more than that margin, the limit is distributed from f_max - g, the guard g the rest,
so that the true force stays within the margin although the estimate is what is held. Per axis,
with the margin m = f_lim - |F_t| (for a loading component below the limit, f_lim - max(|F_t|, |H|),
and a hold where that is negative):

- A component LOADS the tip when it moves along the tip force on that axis, or when the axis
  carries no measurable force (|F_t| at most the noise floor: any motion may start loading it).
  Below the limit (m >= 0) its speed becomes
      min(|x_dot| min(m / f_spring, 1),  v_spring m / f_spring):
  the seed's factor, unchanged far from the limit and zero at it, and a speed envelope: the tip
  approaches the limit no faster than the spring speed v_spring per f_spring of margin left.
  The envelope bounds the force loop's gain by v_spring / f_spring whatever the intent's
  speed, which is what makes the limit hold at every sampling rate the session admits
  (docs/safety.md derives the bound on v_spring from the tissue's stiffness).
- Above the limit (m < 0) the tip BACKS OFF along the measured force's unloading direction,
  -sign(F_t), at v_spring min(-m / f_spring, 1): bounded by the spring speed, reached f_spring
  past the limit. The back-off never depends on the intent's size (a large pose error never
  becomes a large backward speed). An axis above its share whose force is below the noise
  floor (its share is smaller than the noise) is held: there is no direction to back off along.
- A component that UNLOADS the tip (x_dot F_t < 0, |F_t| above the noise floor) passes
  unchanged: backing out is never slowed; above the limit it moves out at least at the back-off
  speed.
- ||f_lim|| = f_max - g, so holding every axis within its share holds the norm within it.
  An intent much smaller than its floor i_0 (noise, tremor: it has no direction) spreads the
  limit evenly, (f_max - g) / sqrt(3) per axis; one much larger distributes it as the seed does.
  Without the floor a hand at rest, whose intent swings through zero, would move the limit from
  axis to axis at random and back the tip off an axis in contact.
The other axes keep moving while one sits at its limit: motion continues along the boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.checks import bounded, check_bounds
from scaling.errors import ScalingError
from scaling.params import check_number

LIMIT_MARGIN = 0.1  # of f_max: how far the true force may exceed the limit (docs/safety.md)
GUARD_SIGMAS = 4.0  # the estimate's error the limit allows for, in its SDs
_EVEN_SHARE = 1.0 / 3.0**0.5
_NO_INTENT = 1e-12  # below this the intent has no direction


@dataclass(frozen=True)
class LimitParams:
    """f_max: the task's tip-force limit (N); f_spring: the virtual spring's force span (N);
    spring_speed: v_spring (m/s), None to let the session choose the largest speed its force
    loop admits (docs/safety.md); intent_floor: i_0, in the intent's unit (N of handle force in
    cooperative mode, m/s of intent in teleoperation), None for the mode's default;
    allow_below_noise: accept an f_max under 4 sensor noise SDs."""

    f_max: float = bounded(0.0075, low=0.0, strict=True, unit="N")
    f_spring: float = bounded(0.0015, low=0.0, strict=True, unit="N; at most f_max")
    spring_speed: float | None = bounded(None, low=0.0, strict=True, unit="m/s; null: the session's")
    intent_floor: float | None = bounded(None, low=0.0, unit="N or m/s, the intent's; null: the mode's")
    allow_below_noise: bool = False

    def __post_init__(self) -> None:
        check_bounds(self, "", ("f_max", "f_spring"), error=ScalingError)
        if self.f_spring > self.f_max:
            raise ScalingError(f"f_spring: expected at most f_max = {self.f_max}, got {self.f_spring}")
        check_bounds(self, "", ("spring_speed", "intent_floor"), error=ScalingError)
        if not isinstance(self.allow_below_noise, bool):
            raise ScalingError(f"allow_below_noise: expected true or false, got {self.allow_below_noise!r}")


def distribute(
    ix: float, iy: float, iz: float, f_max: float, floor: float = 0.0
) -> tuple[float, float, float]:
    """Per-axis limits for an intent vector i and its floor i_0 (scalar kernel of the formula
    in the module docstring)."""
    xx, yy, zz = ix * ix, iy * iy, iz * iz
    third = floor * floor / 3.0
    total = xx + yy + zz + 3.0 * third
    if total <= _NO_INTENT * _NO_INTENT:
        share = f_max * _EVEN_SHARE
        return share, share, share
    scale = f_max / total**0.5
    return (xx + third) ** 0.5 * scale, (yy + third) ** 0.5 * scale, (zz + third) ** 0.5 * scale


def limit_axis(
    velocity: float,
    force: float,
    held: float,
    limit: float,
    f_spring: float,
    spring_speed: float,
    noise_floor: float,
) -> tuple[float, float]:
    """One axis of the law in the module docstring: (limited velocity m/s, seed factor
    clip(margin / f_spring, -1, 1), or 1.0 where the law leaves the axis alone)."""
    measurable = force > noise_floor or force < -noise_floor
    size = force if force >= 0.0 else -force
    margin = limit - size
    # Signs compared, not multiplied: the product of two tiny values underflows to 0.
    unloading = measurable and ((velocity < 0.0 < force) or (force < 0.0 < velocity))
    if margin >= 0.0:
        if unloading:
            return velocity, 1.0
        held_size = held if held >= 0.0 else -held
        if held_size > size:
            margin = limit - held_size
            if margin < 0.0:  # only a rejected reading is over the share: hold, never move
                return 0.0, 0.0
        share = margin / f_spring
        factor = share if share < 1.0 else 1.0
        speed = (velocity if velocity >= 0.0 else -velocity) * factor
        envelope = spring_speed * share
        if envelope < speed:
            speed = envelope
        return (speed if velocity >= 0.0 else -speed), factor
    excess = -margin / f_spring
    back = spring_speed * (excess if excess < 1.0 else 1.0)
    factor = -excess if excess < 1.0 else -1.0
    if not measurable:
        return 0.0, factor
    if unloading and (velocity if velocity >= 0.0 else -velocity) >= back:
        return velocity, factor
    return (-back if force > 0.0 else back), factor


def limit_axis_reference(
    velocity: float,
    force: float,
    held: float,
    limit: float,
    f_spring: float,
    spring_speed: float,
    noise_floor: float,
) -> float:
    """The same law written for reading (tests check the kernel against it)."""
    direction = math.copysign(1.0, force) if abs(force) > noise_floor else 0.0
    margin = limit - abs(force)
    loading = direction == 0.0 or velocity * direction >= 0.0
    if margin >= 0.0:
        if not loading:
            return velocity
        margin = limit - max(abs(force), abs(held))
        if margin < 0.0:  # over the share by a rejected reading alone: hold
            return 0.0
        speed = min(abs(velocity) * min(margin / f_spring, 1.0), spring_speed * margin / f_spring)
        return math.copysign(speed, velocity)
    back_off = spring_speed * min(-margin / f_spring, 1.0)
    if direction == 0.0:
        return 0.0
    if not loading and abs(velocity) >= back_off:
        return velocity
    return -direction * back_off


class TipForceLimiter:
    """Slide 93's law on three axes, in floats (it runs every cycle); `factors`, `limits`,
    `limited` and `backing_off` describe the last call."""

    __slots__ = (
        "backing_off",
        "f_max",
        "f_spring",
        "factors",
        "guard",
        "intent_floor",
        "limited",
        "limits",
        "noise_floor",
        "spring_speed",
    )

    def __init__(
        self,
        params: LimitParams,
        spring_speed: float,
        noise_floor: float,
        intent_floor: float = 0.0,
        guard: float = 0.0,
    ) -> None:
        """noise_floor (N): below it a force has no direction; guard (N): g above."""
        self.spring_speed = check_number(spring_speed, "spring_speed", positive=True)
        self.intent_floor = check_number(intent_floor, "intent_floor", minimum=0.0)
        self.noise_floor = check_number(noise_floor, "noise_floor", minimum=0.0)
        self.guard = check_number(guard, "guard", minimum=0.0)
        if guard >= params.f_max:
            raise ScalingError(
                f"f_max: expected above the estimate's guard {guard:.3g} N, got {params.f_max}"
            )
        self.f_max = params.f_max - guard  # the guarded limit the estimate is held to
        self.f_spring = params.f_spring
        self.factors: tuple[float, float, float] = (1.0, 1.0, 1.0)
        self.limits: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.limited = False
        self.backing_off = False

    def limit(
        self,
        velocity: tuple[float, float, float],
        force: tuple[float, float, float] | list[float],
        intent: tuple[float, float, float],
        held: tuple[float, float, float] | list[float],
    ) -> tuple[float, float, float]:
        """The limited velocity (m/s, world) for a velocity, the filtered tip force (N), the
        intent that distributes the limit (the handle force, or the velocity itself) and the
        readings the filter's gate holds (N, `TipForceFilter.held`)."""
        limits = distribute(intent[0], intent[1], intent[2], self.f_max, self.intent_floor)
        spring, speed, floor = self.f_spring, self.spring_speed, self.noise_floor
        vx, kx = limit_axis(velocity[0], force[0], held[0], limits[0], spring, speed, floor)
        vy, ky = limit_axis(velocity[1], force[1], held[1], limits[1], spring, speed, floor)
        vz, kz = limit_axis(velocity[2], force[2], held[2], limits[2], spring, speed, floor)
        self.limits = limits
        self.factors = (kx, ky, kz)
        self.limited = kx < 1.0 or ky < 1.0 or kz < 1.0
        self.backing_off = kx < 0.0 or ky < 0.0 or kz < 0.0
        return vx, vy, vz


def guard_for(f_max: float, estimate_sigma: float) -> float:
    """g (N): the part of GUARD_SIGMAS estimate SDs that the margin of f_max does not cover."""
    return max(0.0, GUARD_SIGMAS * estimate_sigma - LIMIT_MARGIN * f_max)


def limit_distribution(intent: np.ndarray, f_max: float, floor: float = 0.0) -> np.ndarray:
    """f_lim (N, per axis) for an intent (the handle force, or a commanded velocity)."""
    return np.array(distribute(*np.asarray(intent, dtype=float).tolist(), f_max, floor))


def limit_velocity(
    velocity: np.ndarray,
    tip_force: np.ndarray,
    intent: np.ndarray,
    params: LimitParams,
    spring_speed: float,
    noise_floor: float = 0.0,
    intent_floor: float = 0.0,
    guard: float = 0.0,
    held: np.ndarray | None = None,
) -> np.ndarray:
    """The limited velocity (3,) by the law in the module docstring, for arrays: it runs the
    readable reference, `limit_axis_reference`, not the loop's kernel (tests compare the two).
    `held`: the readings the filter's gate holds (N, 3), None for none."""
    limits = limit_distribution(intent, params.f_max - guard, intent_floor).tolist()
    held_list = [0.0, 0.0, 0.0] if held is None else np.asarray(held, float).tolist()
    return np.array(
        [
            limit_axis_reference(v, f, h, lim, params.f_spring, spring_speed, noise_floor)
            for v, f, h, lim in zip(
                np.asarray(velocity, float).tolist(),
                np.asarray(tip_force, float).tolist(),
                held_list,
                limits,
                strict=True,
            )
        ]
    )
