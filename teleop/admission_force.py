"""What a force protocol (`force_steps`, sims/force_protocol.py) must satisfy before it runs
(docs/study_tissue_characterization.md, "Safety"): it is refused, never cut, where the session
could not hold its levels.

- **The mode.** Only cooperative mode has the admittance x_dot = alpha (F_h - gamma F_t) (seed
  slide 91) whose rest is the level's tip force; without local force minimization, whose lateral
  gain would put the rest elsewhere across the handle force (slides 96-97).
- **The hand.** gamma x the top level within the hand's force ceiling (the hand would hold less).
- **The sensor.** The top level, with the safety layer's 10 % margin, below the tip sensor's
  smallest range: the admittance rests where the *reading* is gamma F_t = F_h, and a clipped
  reading never gets there (the tool would pull on until the tissue failed).
- **The limit.** The top level at most the force the tip-force limit holds the estimate to,
  f_max - g (g the guard of scaling/limiting.py): above it the limit would stop the protocol
  short of its level, silently. A characterization past the tissue's strength sets its limit
  above the top level (configs/sessions/tissue_force_protocol.yaml) or none.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from core.config import ConfigError
from scaling.force_filter import design_force_filter
from scaling.limiting import LIMIT_MARGIN, guard_for

if TYPE_CHECKING:
    from teleop.session.config import SessionConfig


def check_force_protocols(config: SessionConfig) -> None:
    """Refuse (ConfigError naming the key) a `force_steps` step the session cannot hold."""
    for index, step in enumerate(config.script.steps):
        if step.kind == "force_steps":
            _check_protocol(config, index, max(step.levels))


def _check_protocol(config: SessionConfig, index: int, top: float) -> None:
    """The checks of the module docstring for the protocol at script step `index`, whose largest
    level is `top` (N)."""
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
    sensor = config.sim.tip_sensor.range
    if top * (1 + LIMIT_MARGIN) >= sensor:
        raise ConfigError(
            file,
            f"{key}.stop",
            top,
            f"a top level below {sensor / (1 + LIMIT_MARGIN):.4g} N: the tip sensor reads at most"
            f" {sensor:g} N (sim.tip_sensor), and the admittance rests only where it reads the level",
        )
    limit = scaling.limit
    if limit is not None:
        held = limit.f_max - guard_for(limit.f_max, design_force_filter(scaling.filter).estimate_sigma)
        if top > held:
            raise ConfigError(
                file,
                "scaling.limit.f_max",
                limit.f_max,
                f"a limit that holds the protocol's top level {top:g} N ({key}): this one holds the"
                f" tip-force estimate to {held:.4g} N (f_max less its guard, docs/safety.md) and would"
                f" cut the protocol short; raise f_max above {top:g} N plus the guard, or remove the limit",
            )
