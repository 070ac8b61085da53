"""Time-domain passivity at the master's force-feedback port (Hannaford and Ryu 2002).

The observer integrates the energy the teleoperation channel has absorbed from the operator,
    E(n) = - sum_k f(k) . (x(k+1) - x(k))          (J; f the force the channel renders on the
                                                    handle over cycle k, held there, x the handle)
which is dT sum f . v with the sign chosen so that a passive channel keeps E >= 0 (a spring
stores energy, a damper dissipates it). Sampling, delay and high gains make a force-feedback
loop active: it returns more energy than it took, and E falls below zero. The controller then
adds variable damping for the next cycle,
    alpha = -E_pred / (dT v^2),   E_pred = E - dT f . v   (the energy left if f is held),
capped at `damping_share` of the device's damping limit, with v^2 floored at `min_velocity`^2
(docs/safety.md), so that E returns to zero; the damping's own dissipation is observed with the
rest. When the cap leaves E_pred < 0 (a high feedback gain on a device with little damping to
render: a Touch's 4 N s/m), the channel's force is scaled down, direction kept, to the power
the energy left allows, f . v <= E / dT: a force the device can always render, where more
damping would be a sampled damper beyond its limit. The port watched is the feedback channel
(the scaled tip force): virtual fixtures are local and passive by their own check (slides
103-106), and a fixture's bias, a conservative field, would read as active on every approach
to its surface.
"""

from __future__ import annotations

from dataclasses import dataclass

from core.checks import bounded
from scaling.params import check_number


@dataclass(frozen=True)
class PassivityParams:
    """enabled: the controller acts (the observer always runs); damping_share: its cap as a
    share of the device's max damping; min_velocity (m/s): the floor of |v| in alpha."""

    enabled: bool = True
    damping_share: float = bounded(0.9, low=0.0, strict=True, high=1.0)
    min_velocity: float = bounded(0.01, low=0.0, strict=True, unit="m/s")

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ValueError(f"passivity.enabled: expected true or false, got {self.enabled!r}")
        for name in ("damping_share", "min_velocity"):
            check_number(getattr(self, name), f"passivity.{name}", positive=True)
        if self.damping_share > 1:
            raise ValueError(
                f"passivity.damping_share: expected a number in (0, 1], got {self.damping_share}"
            )


class PassivityController:
    """Observer and controller of one port. Each cycle: `observe` the handle's position,
    `control` the channel's force (the result is what the channel asks the device for), and
    `rendered(share)`: the share of it the device's safety layer let through, so that the
    observer integrates the force actually rendered (Hannaford and Ryu observe the output)."""

    def __init__(self, params: PassivityParams, max_damping: float, period: float) -> None:
        self.params = params
        self.max_alpha = params.damping_share * max_damping
        self.period = period
        self._v_floor = params.min_velocity**2
        self.energy = 0.0  # J, absorbed from the operator so far
        self.damping = 0.0  # N s/m, added this cycle
        self.scale = 1.0  # the share of the channel's force rendered this cycle
        self._force = (0.0, 0.0, 0.0)  # rendered over the current cycle
        self._position: tuple[float, float, float] | None = None

    def observe(self, x: float, y: float, z: float) -> float:
        """Account the work of the force rendered since the last call; returns E (J)."""
        previous = self._position
        if previous is not None:
            fx, fy, fz = self._force
            self.energy -= fx * (x - previous[0]) + fy * (y - previous[1]) + fz * (z - previous[2])
        self._position = (x, y, z)
        return self.energy

    def control(
        self, fx: float, fy: float, fz: float, vx: float, vy: float, vz: float
    ) -> tuple[float, float, float]:
        """The channel's force (N) with the damping that keeps the port passive, at velocity v."""
        damping = 0.0
        self.scale = 1.0
        if self.params.enabled:
            dt = self.period
            predicted = self.energy - dt * (fx * vx + fy * vy + fz * vz)
            if predicted < 0.0:
                speed2 = max(vx * vx + vy * vy + vz * vz, self._v_floor)
                damping = min(-predicted / (dt * speed2), self.max_alpha)
                fx, fy, fz = fx - damping * vx, fy - damping * vy, fz - damping * vz
                power = fx * vx + fy * vy + fz * vz  # W the channel would give the hand
                allowed = max(self.energy, 0.0) / dt
                if power > allowed:
                    self.scale = allowed / power
                    fx, fy, fz = fx * self.scale, fy * self.scale, fz * self.scale
        self.damping = damping
        self._force = (fx, fy, fz)
        return fx, fy, fz

    def rendered(self, share: float) -> None:
        """The device rendered `share` (0-1) of the force `control` returned."""
        if share != 1.0:
            fx, fy, fz = self._force
            self._force = (fx * share, fy * share, fz * share)
