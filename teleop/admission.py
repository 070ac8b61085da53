"""What a session must satisfy before it runs: configurations that cannot be honoured are
refused with the reason, never run (docs/safety.md lists each rule and its source).

- The tip-force limit must be measurable: at least 4 SDs of the noise of the estimate it acts
  on, for a force along the tip sensor's noisiest tool axis (the fast filter's noise gain times
  that axis' reading SD; unless `scaling.limit.allow_below_noise`), and below the sensor's
  smallest range. The filters must be designed for at least that axis' noise, or their gate
  rejects honest readings (docs/sensing.md).
- Every force-to-velocity loop must be stable at the session's rates with a gain margin of 2
  (`scaling.stability`): uForce and the limiter's spring against the declared tissue, and the
  cooperative admittance against the hand holding the handle. The limiter's spring speed is
  chosen here when the file leaves it out: the largest the criterion admits, at most the
  robot's tip speed.
- A limit is not admitted against a phantom the tool collides with (its stiffness is not
  declared).
- Speeds must be reachable: a scripted hand speed (the tool's, in cooperative mode; the
  master's, mapped by the scale, in teleoperation) at most the robot's tip speed bound, a
  master speed below the master's brake velocity, and the mapping's correction loop stable.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from core.config import TICK_S
from core.config import ConfigError as SessionConfigError
from scaling.force_filter import design_force_filter, noise_gain
from scaling.limiting import LIMIT_MARGIN, guard_for
from scaling.local_minimization import effective_lateral_gain
from scaling.stability import FilterGains, Impedance, TipPath, admitted, gain_margin, largest_gain

if TYPE_CHECKING:  # the session's config module imports admission when it loads a session
    from sims.operator import ScriptStep
    from teleop.session.config import SessionConfig

NOISE_SIGMAS = 4.0  # the smallest limit, in tip-sensor noise SDs
SAFETY_MARGIN = LIMIT_MARGIN  # of the limit: a sensed force above (1 + margin) f_max is over it
VIOLATION_TIME = 0.05  # s: over the limit this long is a violation (exit code 3)


@dataclass(frozen=True)
class Admission:
    """What the checks found: the loop period (s), the spring speed the limiter runs with
    (m/s; None without a limit), and the force loop's gain margin (admitted at >= 2; None when
    it was not computed)."""

    period: float
    spring_speed: float | None
    gain_margin: float | None


def admit(config: SessionConfig) -> Admission:
    """Check `config`; raise SessionConfigError naming the key and the reason, or admit it."""
    _check_filters_see_the_noise(config)
    _check_limit_is_measurable(config)
    _check_phantom(config)
    spring_speed, margin = _check_loops(config)
    _check_speeds(config)
    _check_approach(config)
    _check_feedback_noise(config)
    return Admission(loop_period(config), spring_speed, margin)


def loop_period(config: SessionConfig) -> float:
    """The period of the force loops (s): in teleoperation the controller's, which limits the
    intent every cycle with the latest tip-force estimate (filtered at every reading); in
    cooperative mode the slower of the master loop (which runs the scaling) and the controller
    when one divides the other, else their sum less a tick: a twist can wait up to a controller
    period for its first cycle and is held until the next master cycle's reaches one."""
    if config.teleop is not None:
        return config.control_every * TICK_S
    master, control = config.master_every, config.control_every
    if master % control == 0 or control % master == 0:
        return max(master, control) * TICK_S
    return (master + control - 1) * TICK_S


def _check_filters_see_the_noise(config: SessionConfig) -> None:
    """Each filter's design noise at least the tip sensor's noisiest reading SD: its gate
    (gate_sigma innovation SDs) is set from the design, and a filter designed for 0.25 mN on a
    2 mN axis rejects about a third of the honest readings there (docs/sensing.md)."""
    noisiest = config.sim.tip_sensor.worst_reading_sigma
    for key, params in (
        ("filter", config.scaling.filter),
        ("feedback_filter", config.scaling.feedback_filter),
    ):
        if params.measurement_noise < noisiest * (1 - 1e-9):
            raise SessionConfigError(
                config.file,
                f"scaling.{key}.measurement_noise",
                params.measurement_noise,
                f"at least {noisiest:.4g} N, the tip sensor's reading SD on its noisiest tool axis"
                " (sim.tip_sensor): a filter designed for less noise gates honest readings out"
                " (leave it out to take the sensor's)",
            )


def estimate_noise(config: SessionConfig) -> float:
    """The SD (N) of the limit's estimate for a force along the tip sensor's noisiest tool
    axis: the fast filter's noise gain times that axis' reading SD. A world axis' filter sees
    the tool axes mixed by the tool's rotation, never more than the noisiest one."""
    gain = noise_gain(design_force_filter(config.scaling.filter))
    return gain * config.sim.tip_sensor.worst_reading_sigma


def _check_limit_is_measurable(config: SessionConfig) -> None:
    limit, sensor, file = config.scaling.limit, config.sim.tip_sensor, config.file
    if limit is None:
        return
    sigma = estimate_noise(config)
    floor = NOISE_SIGMAS * sigma
    if limit.f_max < floor and not limit.allow_below_noise:
        raise SessionConfigError(
            file,
            "scaling.limit.f_max",
            limit.f_max,
            f"at least {floor:.3g} N, 4 SDs of the limit's estimate ({sigma * 1e3:.3g} mN: the tip"
            f" sensor's {sensor.worst_reading_sigma * 1e3:.3g} mN on its noisiest axis through the"
            " filter), or the limit drowns in it (set scaling.limit.allow_below_noise: true to run"
            " it anyway)",
        )
    guard = guard_for(limit.f_max, design_force_filter(config.scaling.filter).estimate_sigma)
    if limit.f_max <= guard:
        raise SessionConfigError(
            file,
            "scaling.limit.f_max",
            limit.f_max,
            f"above {guard:.3g} N: the limit is held on an estimate, and 4 of its SDs less the"
            " 10 % margin leave nothing of a smaller one (docs/safety.md), allow_below_noise or not",
        )
    if limit.f_max * (1 + SAFETY_MARGIN) >= sensor.range:
        raise SessionConfigError(
            file,
            "scaling.limit.f_max",
            limit.f_max,
            f"below {sensor.range / (1 + SAFETY_MARGIN):.3g} N: the tip sensor saturates at"
            f" {sensor.range:g} N on its smallest-range axis (sim.tip_sensor), so a larger force"
            " could not be seen along it",
        )


def _tissue_compliance(config: SessionConfig) -> Impedance:
    """The tissue's stiffness (N/m) and damping (N s/m) at the largest force the loop may
    hold, (1 + margin) f_max or the sensor's range without a limit (both grow with the force),
    plus the tip's mass beyond the tip sensor (its inertia is read as force)."""
    tip = Impedance(mass=config.sim.tool.tip_mass)
    spec = config.sim.tissue
    if spec is None:  # free space, or a phantom the controller keeps the tool off
        return tip
    limit = config.scaling.limit
    force = limit.f_max * (1 + SAFETY_MARGIN) if limit is not None else config.sim.tip_sensor.range
    params = spec.params
    return tip + Impedance(params.stiffness_at(force), params.damping_at(force))


def _hand(config: SessionConfig) -> Impedance:
    """What cooperative admittance pushes against: the hand's impedance on the handle, and the
    tool's mass beyond the handle sensor. Nothing in teleoperation (the master is elsewhere)."""
    if config.scaling.mode != "cooperative":
        return Impedance()
    tool = config.sim.tool
    return Impedance(
        config.hand.stiffness, config.hand.damping, tool.handle_mass + tool.shaft_mass + tool.tip_mass
    )


@dataclass(frozen=True)
class _Loop:
    """A session's force loop as `scaling.stability` models it."""

    hand: Impedance  # per unit of alpha
    tip: Impedance  # per unit of tip gain
    alpha: float
    uforce: float  # alpha gamma (0 in teleoperation)
    fast: FilterGains  # the limit's estimate
    smooth: FilterGains  # uForce's
    ticks: int

    def paths(self, spring_gain: float | None = None) -> tuple[Impedance, list[TipPath]]:
        tips = [(self.tip.times(self.uforce), self.smooth)]
        if spring_gain is not None:
            tips.append((self.tip.times(spring_gain), self.fast))
        return self.hand.times(self.alpha), tips

    def largest_spring_speed(self, f_spring: float) -> float:
        """The largest v_spring (m/s) the loop admits beside uForce; 0 when uForce alone is not."""
        hand, tips = self.paths()
        return f_spring * largest_gain(hand, tips, (self.tip, self.fast), TICK_S, self.ticks)

    def describe(self) -> str:
        tip, hand = self.tip, self.hand
        parts = [f"the tip's {tip.stiffness:.4g} N/m, {tip.damping:.4g} N s/m and {tip.mass * 1e3:.3g} g"]
        if hand.mass:
            on = f"on a {hand.mass * 1e3:.3g} g tool"
            parts.append(f"the hand's {hand.stiffness:g} N/m and {hand.damping:g} N s/m {on}")
        return f"{' and '.join(parts)} at a {self.ticks:g} ms loop period"


def force_loop(config: SessionConfig) -> _Loop:
    scaling = config.scaling
    alpha, uforce = 0.0, 0.0
    if scaling.mode == "cooperative":
        a, lateral = scaling.admittance, scaling.lateral
        gamma = a.gamma if lateral is None else max(a.gamma, effective_lateral_gain(a.gamma, lateral))
        alpha, uforce = a.alpha, a.alpha * gamma
    return _Loop(
        _hand(config),
        _tissue_compliance(config),
        alpha,
        uforce,
        FilterGains(*design_force_filter(scaling.filter).gain),
        FilterGains(*design_force_filter(scaling.feedback_filter).gain),
        round(loop_period(config) / TICK_S),
    )


def _check_loops(config: SessionConfig) -> tuple[float | None, float]:
    """(the limiter's spring speed, None without a limit; the loop's gain margin)."""
    file, limit, loop = config.file, config.scaling.limit, force_loop(config)
    if not admitted(*loop.paths(), TICK_S, loop.ticks):
        raise SessionConfigError(
            file,
            "scaling.admittance.alpha",
            loop.alpha,
            f"a stable admittance and uForce loop with gain margin 2 against {loop.describe()}"
            f" (docs/safety.md); at most {_largest_alpha(loop):.3g}",
        )
    if limit is None:
        return None, gain_margin(*loop.paths(), TICK_S, loop.ticks)
    largest = loop.largest_spring_speed(limit.f_spring)
    if limit.spring_speed is not None and limit.spring_speed > largest:
        raise SessionConfigError(
            file,
            "scaling.limit.spring_speed",
            limit.spring_speed,
            f"at most {largest:.4g} m/s: the limiter's spring (slope spring_speed / f_spring) against"
            f" {loop.describe()} needs it for a gain margin of 2 (docs/safety.md)",
        )
    speed = limit.spring_speed if limit.spring_speed is not None else min(largest, config.sim.max_tip_speed)
    if speed <= 0.0:
        raise SessionConfigError(
            file,
            "scaling.admittance.alpha",
            loop.alpha,
            "room for the limiter's spring: uForce uses the whole margin",
        )
    return speed, gain_margin(*loop.paths(speed / limit.f_spring), TICK_S, loop.ticks)


def _largest_alpha(loop: _Loop) -> float:
    """The largest alpha the loop admits, for the advice in a refusal (geometric bisection)."""
    gamma = loop.uforce / loop.alpha
    low, high = 1e-9, 1e3
    while high / low > 1.001:
        middle = math.sqrt(low * high)
        trial = dataclasses.replace(loop, alpha=middle, uforce=middle * gamma)
        low, high = (middle, high) if admitted(*trial.paths(), TICK_S, loop.ticks) else (low, middle)
    return low


def _check_phantom(config: SessionConfig) -> None:
    """A limit against a phantom the tool collides with cannot be admitted: its stiffness is
    PyBullet's rigid contact's, which no file declares."""
    phantom = config.sim.phantom
    if config.scaling.limit is not None and phantom is not None and phantom.collide:
        raise SessionConfigError(
            config.file,
            "sim.phantom.collide",
            True,
            "false with a tip-force limit: a rigid phantom's contact stiffness is not declared, so no"
            " force loop against it can be admitted (keep the tool off it with constraints instead)",
        )


def _check_feedback_noise(config: SessionConfig) -> None:
    """Teleoperation: the feedback gain must not render the noise (4 SDs) of the estimate the
    operator feels at the
    device's peak force, or the master would shake the hand with noise and its start-up gate,
    which waits for a quiet command, could never open."""
    teleop = config.teleop
    if teleop is None:
        return
    feedback = config.scaling.feedback
    noise = NOISE_SIGMAS * design_force_filter(config.scaling.feedback_filter).estimate_sigma
    if feedback.gamma * noise >= teleop.device.max_force:
        raise SessionConfigError(
            config.file,
            "scaling.feedback.gamma",
            feedback.gamma,
            f"below {teleop.device.max_force / noise:.4g}: gamma times 4 SDs of the fed-back estimate's noise"
            f" ({noise * 1e3:.3g} mN) would reach the {teleop.device.name}'s peak force"
            f" {teleop.device.max_force:g} N",
        )


def _path_speed(step: ScriptStep, axis_speed: float) -> float:
    """The hand's largest speed along a scripted move: ruckig limits each axis to the segment's
    speed and synchronizes them, so a diagonal move runs |d| / max|d_i| times faster (up to
    sqrt 3); a move_to or a path, whose direction depends on where it starts, counts as the
    worst diagonal."""
    direction = step.vector if step.kind in ("move_by", "peel") else None
    if direction is not None and max(map(abs, direction)) > 0:
        return axis_speed * math.hypot(*direction) / max(map(abs, direction))
    return axis_speed * math.sqrt(3.0)


def _approach_speed(config: SessionConfig) -> float:
    """The fastest tip speed (m/s) the script asks for: the hand's path speed (times the
    mapping's scale, plus the pose correction's speed, in teleoperation), at most the robot's."""
    teleop, hand = config.teleop, config.hand
    scale = teleop.mapping.scale if teleop is not None else 1.0
    correction = teleop.mapping.correction_speed if teleop is not None else 0.0
    fastest = 0.0
    for step in config.script.steps:
        if step.moves:
            axis = min(step.speed, hand.max_velocity) if step.speed is not None else hand.max_velocity
            fastest = max(fastest, _path_speed(step, axis))
    return min(fastest * scale + correction, config.sim.max_tip_speed)


def _check_approach(config: SessionConfig) -> None:
    """The limiter's spring band must take two loop periods to cross at the fastest approach:
    k v T <= f_spring / 2, k the tissue's stiffness at the limit. One period for the reading to
    reach the estimate, one for the backed-off command to act: a narrower band is crossed before
    the limiter sees it, and the force overshoots (1.16 f_max at scale 2 against the 1 mN
    slab, docs/safety.md)."""
    limit = config.scaling.limit
    if limit is None or config.sim.tissue is None:
        return
    stiffness = _tissue_compliance(config).stiffness
    speed, period = _approach_speed(config), loop_period(config)
    rise = stiffness * speed * period
    if rise > limit.f_spring / 2:
        raise SessionConfigError(
            config.file,
            "scaling.limit.f_spring",
            limit.f_spring,
            f"at least {2 * rise:.3g} N: an approach at {speed:.3g} m/s into the tissue's"
            f" {stiffness:.3g} N/m raises the force {rise * 1e3:.3g} mN per {period * 1e3:g} ms loop"
            " period, and the band must take two periods to cross (or slow the script down)",
        )


def _check_speeds(config: SessionConfig) -> None:
    teleop, file, hand = config.teleop, config.file, config.hand
    bound = config.sim.max_tip_speed
    scale = teleop.mapping.scale if teleop is not None else 1.0
    for index, step in enumerate(config.script.steps):
        if not step.moves:
            continue
        given = step.speed is not None
        axis = min(step.speed, hand.max_velocity) if given else hand.max_velocity
        speed = _path_speed(step, axis)
        key = f"operator.script[{index}].speed" if given else "operator.hand.max_velocity"
        value = step.speed if given else hand.max_velocity
        along = f" (the move's path speed is {speed / axis:.3g} x the per-axis speed)" if speed > axis else ""
        if speed * scale > bound * (1 + 1e-9):
            what = "the tool" if teleop is None else f"the master, times the mapping's scale {scale:g},"
            raise SessionConfigError(
                file,
                key,
                value,
                f"at most {bound / scale * axis / speed:.4g} m/s: {what} would outrun the robot's tip"
                f" speed bound {bound:g} m/s (sim.robot.max_tip_speed){along}",
            )
        if teleop is not None and speed >= teleop.safety.brake_velocity:
            raise SessionConfigError(
                file,
                key,
                value,
                f"below {teleop.safety.brake_velocity * axis / speed:.4g} m/s: the master brakes at"
                f" {teleop.safety.brake_velocity:g} m/s (master.safety.brake_velocity){along}",
            )
    if teleop is not None:
        rate, step = teleop.mapping.correction_rate, config.control_every * TICK_S
        if rate * step > 1.0:
            raise SessionConfigError(
                file,
                "mapping.correction_rate",
                rate,
                f"at most {1.0 / step:.4g} 1/s: k_c T <= 1 keeps the pose correction stable with gain"
                f" margin 2 at the {step * 1e3:g} ms controller period",
            )
