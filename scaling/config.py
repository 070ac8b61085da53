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
  filter: {measurement_noise: 0.002, process_noise: 1.0, gate_sigma: 6.0,   # the limit's estimate
           max_misses: 10, max_rejections: 5}     # measurement_noise: default the tip sensor's
                                                  # noisiest axis (a session passes it)
  feedback_filter: {process_noise: 0.01}            # the smoother estimate the operator feels:
                                                    # the master's feedback, or uForce at the handle
```
"""

from __future__ import annotations

from dataclasses import dataclass

from core import schema as js
from core.config import DEFAULT_RATES, Rates, Reader
from scaling.admittance import AdmittanceParams
from scaling.feedback import FeedbackParams
from scaling.force_filter import FEEDBACK_FILTER, FilterParams
from scaling.limiting import LimitParams
from scaling.local_minimization import LateralParams
from scaling.scalers import CooperativeScaler, TeleopScaler
from scaling.speed_bound import SpeedBound

MODES = ("cooperative", "teleop")
# The filters' measurement noise a session with the default tip sensor gets: its axial noise
# (sims.sensor.TIP_AXIAL, which a leaf cannot import; tests/test_sims_sensing.py checks it).
DEFAULT_SESSION_NOISE = 0.002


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


def parse_scaling(
    data: object,
    file: str,
    key: str = "scaling",
    rates: Rates = DEFAULT_RATES,
    measurement_noise: float | None = None,
) -> ScalingConfig:
    """Validate a parsed `scaling:` mapping; errors name the file and the key path. The
    tip-force filters run at `rates.tick_hz`: they take every reading the slave delivers.
    `measurement_noise` (N): the filters' default `measurement_noise` (a session gives its
    tip sensor's noisiest axis: each world axis' filter is designed for the worst it may get);
    None: FilterParams' own."""
    reader = Reader(file)
    sections = ("mode", "admittance", "limit", "local_minimization", "feedback", "filter", "feedback_filter")
    table = reader.mapping(data, key, (), sections)
    mode = reader.enum(table.get("mode", "cooperative"), f"{key}.mode", MODES)
    lateral = table.get("local_minimization")
    if lateral is not None and mode != "cooperative":
        raise reader.fail(f"{key}.local_minimization", lateral, "no local_minimization in teleop mode")
    limit = table.get("limit")
    rate: dict[str, float] = {"rate_hz": rates.tick_hz}
    if measurement_noise is not None:
        rate["measurement_noise"] = measurement_noise
    return ScalingConfig(
        mode=mode,
        admittance=reader.params(AdmittanceParams, table.get("admittance"), f"{key}.admittance"),
        filter=reader.params(FilterParams, table.get("filter"), f"{key}.filter", rate),
        feedback_filter=reader.params(
            FilterParams,
            table.get("feedback_filter"),
            f"{key}.feedback_filter",
            {**rate, "process_noise": FEEDBACK_FILTER.process_noise},
        ),
        feedback=reader.params(FeedbackParams, table.get("feedback"), f"{key}.feedback"),
        limit=None if limit is None else reader.params(LimitParams, limit, f"{key}.limit"),
        lateral=None
        if lateral is None
        else reader.params(LateralParams, lateral, f"{key}.local_minimization"),
    )


def schema() -> js.Schema:
    """The JSON Schema of a `scaling:` section (null: the defaults). The filters' `rate_hz` is
    the session's tick rate unless the file gives one."""
    section = js.mapping(
        {
            "mode": js.enum(MODES, "The session's mode (default cooperative)."),
            "admittance": js.params(AdmittanceParams),
            "limit": js.params(LimitParams, note="Null or absent: no limiting."),
            "local_minimization": js.params(LateralParams, note="Cooperative mode only."),
            "feedback": js.params(FeedbackParams),
            "filter": js.params(
                FilterParams,
                defaults={"measurement_noise": DEFAULT_SESSION_NOISE},
                note="The limit's tip-force estimate. measurement_noise: default the tip sensor's"
                " noisiest axis (sim.tip_sensor).",
            ),
            "feedback_filter": js.params(
                FilterParams,
                defaults={
                    "process_noise": FEEDBACK_FILTER.process_noise,
                    "measurement_noise": DEFAULT_SESSION_NOISE,
                },
                note="The smoother estimate the operator feels. measurement_noise: default the tip"
                " sensor's noisiest axis.",
            ),
        },
        null=True,
    )
    teleop = {"properties": {"mode": {"const": "teleop"}}, "required": ["mode"]}
    section["if"], section["then"] = teleop, {"properties": {"local_minimization": {"type": "null"}}}
    return section
