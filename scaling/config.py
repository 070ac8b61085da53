"""The `scaling:` section of a session file: validated into frozen parameter dataclasses.

```yaml
scaling:
  mode: cooperative                 # cooperative | teleop
  admittance: {alpha: 0.005, gamma: 500.0}
  limit: {f_max: 0.0075, f_spring: 0.0015,            # N; null or absent: no limiting
          spring_speed: null,                          # m/s; null: the session's largest stable speed
          intent_floor: null,                          # N (cooperative) or m/s (teleop); null: default
          allow_below_noise: false}                    # accept f_max under 4 sensor noise SDs
  local_minimization: {gamma_lateral: 5000.0, sensitivity: 0.5}   # cooperative only
  feedback: {gamma: 500.0, max_force: 3.3}            # teleop: N at the master
  filter: {measurement_noise: 0.00025, process_noise: 1.0, gate_sigma: 6.0,   # the limit's estimate
           max_misses: 10, max_rejections: 5}
  feedback_filter: {process_noise: 0.01}            # the smoother estimate the operator feels:
                                                    # the master's feedback, or uForce at the handle
```
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from scaling.admittance import AdmittanceParams
from scaling.errors import ScalingConfigError, ScalingError
from scaling.feedback import FeedbackParams
from scaling.force_filter import FEEDBACK_FILTER, FilterParams
from scaling.limiting import LimitParams
from scaling.local_minimization import LateralParams
from scaling.scalers import CooperativeScaler, TeleopScaler
from scaling.speed_bound import SpeedBound

MODES = ("cooperative", "teleop")


@dataclass(frozen=True)
class ScalingConfig:
    mode: str
    admittance: AdmittanceParams
    filter: FilterParams
    feedback: FeedbackParams
    limit: LimitParams | None = None
    lateral: LateralParams | None = None
    feedback_filter: FilterParams = FEEDBACK_FILTER

    def build(
        self, speed: SpeedBound | None = None, spring_speed: float | None = None, scale: float = 0.2
    ) -> CooperativeScaler | TeleopScaler:
        """The mode's scaler; `speed` bounds its twist, `spring_speed` replaces the limit's own
        (a session resolves `spring_speed: null` from its force loop), `scale` is the mapping's
        (teleoperation)."""
        if self.mode == "cooperative":
            return CooperativeScaler(
                self.admittance,
                self.filter,
                self.limit,
                self.lateral,
                speed,
                spring_speed,
                self.feedback_filter,
            )
        return TeleopScaler(
            self.feedback, self.filter, self.limit, speed, spring_speed, self.feedback_filter, scale
        )


def _params(cls: type, data: object, file: str, key: str, overrides: dict[str, Any] | None = None) -> Any:
    """Read a parameter dataclass field by field (numbers typed by their defaults)."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScalingConfigError(file, key, data, "a mapping")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name in data:
        if name not in fields:
            raise ScalingConfigError(file, f"{key}.{name}", name, f"one of the keys: {', '.join(fields)}")
    values: dict[str, Any] = dict(overrides or {})
    for name, value in data.items():
        default = fields[name].default
        where = f"{key}.{name}"
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ScalingConfigError(file, where, value, "true or false")
        elif default is None and value is None:
            pass  # an optional value left to its default
        elif isinstance(default, int) and not isinstance(default, bool):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ScalingConfigError(file, where, value, "an integer")
        elif isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise ScalingConfigError(file, where, value, "a finite number")
        values[name] = value
    try:
        return cls(**values)
    except ScalingError as exc:
        field, _, rest = str(exc).partition(": ")
        expected = rest.removeprefix("expected ").rsplit(", got ", 1)[0]
        raise ScalingConfigError(file, f"{key}.{field}", values.get(field), expected) from exc


def parse_scaling(data: object, file: str, key: str = "scaling", rate_hz: float = 1000.0) -> ScalingConfig:
    """Validate a parsed `scaling:` mapping; errors name the file and the key path."""
    sections = ("mode", "admittance", "limit", "local_minimization", "feedback", "filter", "feedback_filter")
    if not isinstance(data, dict):
        raise ScalingConfigError(file, key, data, "a mapping")
    for name in data:
        if name not in sections:
            raise ScalingConfigError(file, f"{key}.{name}", name, f"one of the keys: {', '.join(sections)}")
    mode = data.get("mode", "cooperative")
    if mode not in MODES:
        raise ScalingConfigError(file, f"{key}.mode", mode, f"one of {', '.join(MODES)}")
    lateral = data.get("local_minimization")
    if lateral is not None and mode != "cooperative":
        raise ScalingConfigError(
            file, f"{key}.local_minimization", lateral, "no local_minimization in teleop mode"
        )
    limit = data.get("limit")
    return ScalingConfig(
        mode=mode,
        admittance=_params(AdmittanceParams, data.get("admittance"), file, f"{key}.admittance"),
        filter=_params(FilterParams, data.get("filter"), file, f"{key}.filter", {"rate_hz": rate_hz}),
        feedback_filter=_params(
            FilterParams,
            data.get("feedback_filter"),
            file,
            f"{key}.feedback_filter",
            {"rate_hz": rate_hz, "process_noise": FEEDBACK_FILTER.process_noise},
        ),
        feedback=_params(FeedbackParams, data.get("feedback"), file, f"{key}.feedback"),
        limit=None if limit is None else _params(LimitParams, limit, file, f"{key}.limit"),
        lateral=None
        if lateral is None
        else _params(LateralParams, lateral, file, f"{key}.local_minimization"),
    )
