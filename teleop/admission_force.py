"""What a force protocol (`force_steps`, sims/force_protocol.py) must satisfy before it runs
(docs/study_tissue_characterization.md, "Safety"): it is refused, never cut, where the session
could not hold its levels.

- **The mode.** Only cooperative mode has the admittance x_dot = alpha (F_h - gamma F_t) (seed
  slide 91) whose rest is the level's tip force; without local force minimization, whose lateral
  gain would put the rest elsewhere across the handle force (slides 96-97).
- **The hand.** gamma x the top level within the hand's force ceiling (the hand would hold less),
  and gamma x top x (1 + 10 %) below the handle sensor's smallest range (a clipped handle
  reading holds less than the level: the admittance would rest below it).
- **The sensor.** The top level, with the safety layer's 10 % margin and 4 of the tip sensor's
  worst reading SDs, below its smallest range: top (1 + 10 %) + 4 sigma_r < range. The
  admittance rests where the *reading* is gamma F_t = F_h, and a clipped reading never gets
  there (the tool would pull on until the tissue failed).
- **The limit.** Per axis i of the pull d, the limit holds the estimate's component to its
  share |d_i| (f_max - g) (g the guard of scaling/limiting.py; the intent, the handle force
  gamma F d, lies along d), and slows the approach within f_spring of it. At the top level the
  estimate's component is |d_i| top plus its noise, up to 4 sigma_e (sigma_e the estimate's
  SD): it stays out of the spring zone and under the share when
      |d_i| top + max(|d_i| f_spring, 4 sigma_e) <= |d_i| (f_max - g),
  i.e. top <= (f_max - g) - max(f_spring, 4 sigma_e / |d_i|) for every axis the pull loads
  (docs/study_tissue_characterization.md, "Safety"). Above it the limit backs the tool off on
  the noise's peaks and the dwell settles short of its level, silently. A characterization
  past the tissue's strength sets its limit above that (configs/sessions/tissue_force_protocol.yaml)
  or none.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from core.config import ConfigError
from scaling.force_filter import design_force_filter
from scaling.limiting import LIMIT_MARGIN, guard_for

NOISE_SIGMAS = 4.0  # a reading's (an estimate's) noise the checks allow for, in its SDs
_LOADED = 1e-9  # of the unit pull: an axis share below this carries no load

if TYPE_CHECKING:
    from teleop.session.config import SessionConfig


def check_force_protocols(config: SessionConfig) -> None:
    """Refuse (ConfigError naming the key) a `force_steps` step the session cannot hold."""
    for index, step in enumerate(config.script.steps):
        if step.kind == "force_steps":
            _check_protocol(config, index, max(step.levels))
            _check_limit(config, index, max(step.levels), step.vector)


def _check_protocol(config: SessionConfig, index: int, top: float) -> None:
    """The mode, hand and sensor checks of the module docstring for the protocol at script step
    `index`, whose largest level is `top` (N)."""
    file, key = config.file, f"operator.script[{index}]"
    if config.mode != "cooperative":
        raise ConfigError(
            file,
            f"{key}.force_steps",
            config.mode,
            "a cooperative session (session.mode): the protocol's force is held by uForce's"
            " admittance, which only cooperative mode has",
        )
    scaling = config.scaling
    if scaling.lateral is not None:
        raise ConfigError(
            file,
            "scaling.local_minimization",
            "set",
            "none under a force protocol: its lateral gain moves the admittance's rest off the"
            " protocol's tip force",
        )
    gamma, ceiling = scaling.admittance.gamma, config.hand.force_ceiling
    if gamma * top > ceiling:
        raise ConfigError(
            file,
            f"{key}.stop",
            top,
            f"a top level of at most {ceiling / gamma:.4g} N: the hand holds gamma ({gamma:g}) x the"
            f" level at the handle, and its force_ceiling is {ceiling:g} N (operator.hand)",
        )
    handle = config.sim.handle_sensor.range
    if gamma * top * (1 + LIMIT_MARGIN) >= handle:
        raise ConfigError(
            file,
            f"{key}.stop",
            top,
            f"a top level below {handle / (gamma * (1 + LIMIT_MARGIN)):.4g} N: the hand holds gamma"
            f" ({gamma:g}) x the level at the handle, and the handle sensor reads at most {handle:g} N"
            " (sim.handle_sensor; 10 % margin)",
        )
    tip = config.sim.tip_sensor
    noise = NOISE_SIGMAS * tip.worst_reading_sigma
    if top * (1 + LIMIT_MARGIN) + noise >= tip.range:
        raise ConfigError(
            file,
            f"{key}.stop",
            top,
            f"a top level below {(tip.range - noise) / (1 + LIMIT_MARGIN):.4g} N: the tip sensor reads"
            f" at most {tip.range:g} N (sim.tip_sensor), less 4 of its reading SDs ({noise:.3g} N) and"
            " a 10 % margin, and the admittance rests only where it reads the level",
        )


def _check_limit(config: SessionConfig, index: int, top: float, direction) -> None:
    """The limit check of the module docstring: refused at scaling.limit.f_max when the limit
    would cut the protocol's `top` level (N) along the unit `direction`."""
    scaling, key = config.scaling, f"operator.script[{index}]"
    limit = scaling.limit
    if limit is None:
        return
    sigma = design_force_filter(scaling.filter).estimate_sigma
    held = limit.f_max - guard_for(limit.f_max, sigma)
    shares = [abs(float(d)) for d in direction if abs(float(d)) > _LOADED]
    allowed = held - max(limit.f_spring, NOISE_SIGMAS * sigma / min(shares))
    if top > allowed:
        raise ConfigError(
            config.file,
            "scaling.limit.f_max",
            limit.f_max,
            f"a limit that holds the protocol's top level {top:g} N ({key}): this one holds the"
            f" tip-force estimate to {held:.4g} N (f_max less its guard, docs/safety.md), and a level"
            f" above {allowed:.4g} N (that less the spring zone f_spring or 4 estimate SDs"
            f" ({sigma:.3g} N) over the pull's smallest axis share, docs/study_tissue_characterization.md)"
            " is cut short by the limit; raise f_max, or remove the limit",
        )
