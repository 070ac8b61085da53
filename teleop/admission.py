"""What a session must satisfy before it runs: configurations that cannot be honoured are
refused with the reason, never run (docs/safety.md lists each rule and its source).

- The tip-force limit must be measurable: at least 4 SDs of the noise of the estimate it acts
  on, for a force along the tip sensor's noisiest tool axis (the fast filter's noise gain times
  that axis' reading SD; unless `scaling.limit.allow_below_noise`), and below the sensor's
  smallest range. The filters must be designed for at least that axis' noise, or their gate
  rejects honest readings (docs/sensing.md).
- Every force-to-velocity loop must be stable at the session's rates with a gain margin of 2
  (`scaling.stability`): uForce and the limiter's spring against each declared tissue layer
  and all of them at once (the stiffest the tip can touch: their forces add), and the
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
from scaling.errors import ScalingError
from scaling.force_filter import design_force_filter, noise_gain
from scaling.limiting import LIMIT_MARGIN, guard_for
from scaling.local_minimization import effective_lateral_gain
from scaling.stability import FilterGains, Impedance, TipPath, admitted, gain_margin, largest_gain
from sims.script import PATHS
from teleop.admission_force import check_force_protocols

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
    # a force protocol's levels, every mode (docs/study_tissue_characterization.md)
    check_force_protocols(config)
    if config.freehand is not None:
        return _admit_freehand(config)
    _check_filters_see_the_noise(config)
    _check_limit_is_measurable(config)
    _check_phantom(config)
    spring_speed, margin = _check_loops(config)
    _check_speeds(config)
    _check_approach(config)
    _check_feedback_noise(config)
    _check_pushes(config)
    return Admission(loop_period(config), spring_speed, margin)


def _admit_freehand(config: SessionConfig) -> Admission:
    """A freehand session commands nothing (no robot: no limit, speed bound or force loop to
    admit); what it simulates must still be stable: the hand's spring and damper, sampled at the
    tick, on the free tool's mass, and the grip's rotational ones, sampled at each physics step,
    on its smallest moment of inertia about the grip (the shaft's axis), each with a gain
    margin of 2 (sims/grip.py `sampled_margin`)."""
    from sims.freehand_tool import grip_inertia, tool_mass
    from sims.grip import sampled_margin

    if config.sim.tissues:
        # The tip against a tissue on the free tool is a loop of its own (the tissue's stiffness
        # on the tool's mass at the tip, sampled at the physics step): unchecked, a stiff slab
        # reached 112 N in review, a numerical blow-up reported as a result.
        raise SessionConfigError(
            config.file,
            "sim.tissues",
            f"{len(config.sim.tissues)} tissue(s)",
            "no tissue in freehand mode (yet): the free tool's contact with a tissue has no"
            " stability check; freehand sessions trace paths over phantoms (docs/freehand.md)",
        )
    tool, hand, grip = config.sim.tool, config.hand, config.freehand.grip
    inertia = min(grip_inertia(tool))
    timestep = TICK_S / config.physics_substeps
    loops = (
        ("operator.hand.damping", hand.damping, hand.stiffness, hand.damping, tool_mass(tool), TICK_S, "kg"),
        (
            "freehand.grip.rotational_damping",
            grip.rotational_damping,
            grip.rotational_stiffness,
            grip.rotational_damping,
            inertia,
            timestep,
            "kg m^2",
        ),
    )
    for key, value, stiffness, damping, mass, period, unit in loops:
        margin = sampled_margin(stiffness, damping, mass, period)
        if margin < 2.0:
            raise SessionConfigError(
                config.file,
                key,
                value,
                f"a gain margin of 2 (it is {margin:.3g}): the spring {stiffness:g} and damper {damping:g}"
                f" sampled every {period * 1e3:g} ms on the tool's {mass:.3g} {unit} (sim.robot.tool)"
                " would shake it apart (docs/freehand.md)",
            )
    return Admission(TICK_S, None, None)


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
    """Each filter's design noise at least the tip sensor's noisiest reading SD, and a design that
    converges (scaling.force_filter.design_force_filter). The noise: its gate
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
        try:
            design_force_filter(params)
        except ScalingError as exc:  # a design that cannot converge: refused here, at its key
            raise SessionConfigError(
                config.file,
                f"scaling.{key}.process_noise",
                params.process_noise,
                f"a filter design that converges for a measurement noise of"
                f" {params.measurement_noise:.4g} N ({exc})",
            ) from None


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
    for axis, own in (("transverse", sensor.transverse), ("axial", sensor.axial)):
        if own.quantization > 2.0 * own.noise:
            # Coarser than that, a reading's error is deterministic (up to q / 2 on a still
            # force) and no filter averages it away: the estimate's SD says nothing of it.
            raise SessionConfigError(
                file,
                f"sim.tip_sensor.{axis}.quantization",
                own.quantization,
                f"at most 2 noise SDs of that axis ({2.0 * own.noise:.3g} N) under a tip-force"
                " limit: a coarser resolution's error is no noise the filter averages",
            )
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


def _tissue_compliances(config: SessionConfig) -> list[Impedance]:
    """What the tip may push against: each tissue layer's stiffness (N/m) and damping (N s/m) at
    the largest force the loop may hold, (1 + margin) f_max or the sensor's range without a
    limit (both grow with the force), alone and, with several layers, all at once (their forces
    add: a flap pulls while the tip presses its substrate), each plus the tip's mass beyond the
    tip sensor (its inertia is read as force). The last is the stiffest the tip can touch."""
    tip = Impedance(mass=config.sim.tool.tip_mass)
    laws = [law for spec in config.sim.tissues for law in spec.layers()]
    if not laws:  # free space, or a phantom the controller keeps the tool off
        return [tip]
    limit = config.scaling.limit
    force = limit.f_max * (1 + SAFETY_MARGIN) if limit is not None else config.sim.tip_sensor.range
    layers = [Impedance(law.stiffness_at(force), law.damping_at(force)) for law in laws]
    alone = [tip + layer for layer in layers]
    if len(layers) == 1:
        return alone
    together = tip
    for layer in layers:
        together = together + layer
    return [*alone, together]


def _tissue_compliance(config: SessionConfig) -> Impedance:
    """The stiffest the tip can touch: every layer at once (`_tissue_compliances`' last)."""
    return _tissue_compliances(config)[-1]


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
    """The force loop against the stiffest the tip can touch (every layer at once)."""
    return force_loops(config)[-1]


def force_loops(config: SessionConfig) -> list[_Loop]:
    """The force loop against each of `_tissue_compliances` (one without layers): every one must
    be admitted, and the limiter's spring speed is the least any admits."""
    loop = _force_loop(config, _tissue_compliances(config)[0])
    return [dataclasses.replace(loop, tip=tip) for tip in _tissue_compliances(config)]


def _force_loop(config: SessionConfig, tip: Impedance) -> _Loop:
    scaling = config.scaling
    alpha, uforce = 0.0, 0.0
    if scaling.mode == "cooperative":
        a, lateral = scaling.admittance, scaling.lateral
        gamma = a.gamma if lateral is None else max(a.gamma, effective_lateral_gain(a.gamma, lateral))
        alpha, uforce = a.alpha, a.alpha * gamma
    return _Loop(
        _hand(config),
        tip,
        alpha,
        uforce,
        FilterGains(*design_force_filter(scaling.filter).gain),
        FilterGains(*design_force_filter(scaling.feedback_filter).gain),
        round(loop_period(config) / TICK_S),
    )


def _check_loops(config: SessionConfig) -> tuple[float | None, float]:
    """(the limiter's spring speed, None without a limit; the least gain margin of the loops
    against each layer and all of them, `force_loops`)."""
    file, limit, loops = config.file, config.scaling.limit, force_loops(config)
    for loop in loops:
        if not admitted(*loop.paths(), TICK_S, loop.ticks):
            raise SessionConfigError(
                file,
                "scaling.admittance.alpha",
                loop.alpha,
                f"a stable admittance and uForce loop with gain margin 2 against {loop.describe()}"
                f" (docs/safety.md); at most {_largest_alpha(loop):.3g}",
            )
    if limit is None:
        return None, min(gain_margin(*loop.paths(), TICK_S, loop.ticks) for loop in loops)
    largest, loop = min((loop.largest_spring_speed(limit.f_spring), i) for i, loop in enumerate(loops))
    loop = loops[loop]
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
    return speed, min(gain_margin(*loop.paths(speed / limit.f_spring), TICK_S, loop.ticks) for loop in loops)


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


def _check_pushes(config: SessionConfig) -> None:
    """A scripted push the hand's force ceiling would cut is refused: the script asks for a force
    the hand does not give (the ceiling binds on tremor or drift, counted; never on the script)."""
    ceiling = config.hand.force_ceiling
    for index, step in enumerate(config.script.steps):
        if step.kind == "push" and math.hypot(*step.force) > ceiling:
            raise SessionConfigError(
                config.file,
                f"operator.script[{index}].push",
                step.force.tolist(),
                f"a force of at most {ceiling:g} N (norm), the hand's force_ceiling (operator.hand)",
            )


def _path_speed(step: ScriptStep, axis_speed: float) -> float:
    """The plan's largest speed along a scripted move: ruckig limits each axis to the segment's
    speed and synchronizes them, so a diagonal move runs |d| / max|d_i| times faster (up to
    sqrt 3); a move_to or a follow, whose direction depends on where it starts, counts as the
    worst diagonal. A path (trace_path, approach, peel) is planned at its speed along the path."""
    if step.kind in PATHS:
        return axis_speed
    direction = step.vector if step.kind == "move_by" else None
    if direction is not None and max(map(abs, direction)) > 0:
        return axis_speed * math.hypot(*direction) / max(map(abs, direction))
    return axis_speed * math.sqrt(3.0)


def _hand_speed(config: SessionConfig, step: ScriptStep) -> tuple[float, float]:
    """The planned speed (per axis, or along a path) of a move, and the hand's largest speed on
    it (m/s): the plan's, plus the seen error's correction at its speed limit (sims/operator.py)."""
    hand = config.hand
    axis = hand.speed(step.speed)
    return axis, _path_speed(step, axis) + hand.correction_speed


def _approach_speed(config: SessionConfig) -> float:
    """The fastest tip speed (m/s) the script asks for: the hand's path speed (times the
    mapping's scale, plus the pose correction's speed, in teleoperation), at most the robot's."""
    teleop = config.teleop
    scale = teleop.mapping.scale if teleop is not None else 1.0
    correction = teleop.mapping.correction_speed if teleop is not None else 0.0
    fastest = 0.0
    for step in config.script.steps:
        if step.moves:
            fastest = max(fastest, _hand_speed(config, step)[1])
    return min(fastest * scale + correction, config.sim.max_tip_speed)


def _check_approach(config: SessionConfig) -> None:
    """The limiter's spring band must take two loop periods to cross at the fastest approach:
    k v T <= f_spring / 2, k the tissue's stiffness at the limit. One period for the reading to
    reach the estimate, one for the backed-off command to act: a narrower band is crossed before
    the limiter sees it, and the force overshoots (1.16 f_max at scale 2 against the 1 mN
    slab, docs/safety.md)."""
    limit = config.scaling.limit
    if limit is None or not config.sim.tissues:
        return
    stiffness = _tissue_compliance(config).stiffness  # every layer at once: the stiffest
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
    """A scripted move's hand speed (the plan's, plus the correction's) within the robot's tip
    speed bound (over the mapping's scale) and below the master's brake velocity."""
    teleop, file, hand = config.teleop, config.file, config.hand
    bound = config.sim.max_tip_speed
    scale = teleop.mapping.scale if teleop is not None else 1.0
    correction = hand.correction_speed
    for index, step in enumerate(config.script.steps):
        if not step.moves:
            continue
        given = step.speed is not None
        axis, speed = _hand_speed(config, step)
        ratio = (speed - correction) / axis  # the plan's speed per unit of the scripted one
        key = f"operator.script[{index}].speed" if given else "operator.hand.max_velocity"
        value = step.speed if given else hand.max_velocity
        along = f" (the move's path speed is {ratio:.3g} x the per-axis speed)" if ratio > 1 else ""
        plus = f", plus the hand's correction_speed {correction:g} m/s" if correction else ""
        if speed * scale > bound * (1 + 1e-9):
            what = "the tool" if teleop is None else f"the master, times the mapping's scale {scale:g},"
            raise SessionConfigError(
                file,
                key,
                value,
                f"at most {(bound / scale - correction) / ratio / hand.speed_factor:.4g} m/s: {what} would"
                f" outrun the robot's tip speed bound {bound:g} m/s (sim.robot.max_tip_speed){along}{plus}",
            )
        if teleop is not None and speed >= teleop.safety.brake_velocity:
            raise SessionConfigError(
                file,
                key,
                value,
                f"below {(teleop.safety.brake_velocity - correction) / ratio / hand.speed_factor:.4g} m/s:"
                f" the master brakes at {teleop.safety.brake_velocity:g} m/s"
                f" (master.safety.brake_velocity){along}{plus}",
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
