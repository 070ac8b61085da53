"""A simulated session from a YAML file: operator -> scaling -> controller -> slave -> sensors.

One tick is 1 ms of simulated time. Three rates are configurable in the `session` section:
`physics_rate_hz` (1000 Hz times a whole number: that many physics steps per tick, the tissue
force and sensors updated at each), `master_loop_rate_hz` (the master loop and the scaling,
1000 Hz divided by a whole number) and `controller_rate_hz` (likewise; the servo setpoint moves
linearly to each new target over the physics steps of one controller period). The hand, the
operator script and the master device's dynamics run every tick. Each mode is a pipeline whose
`tick` reads in its documented order: `cooperative.CooperativePipeline` (steady hand),
`teleoperated.TeleopPipeline` (master/slave) and `freehand.FreehandPipeline` (the hand holds the
tool, no robot: docs/freehand.md); `runner.run_session` runs any. Deterministic for
a seed; runs as fast as it can unless `realtime`. The file is read and validated by
`teleop.session.config.load_session` (re-exported here) and admitted by `teleop.admission`.
"""

from sims.errors import SimError
from teleop.session.config import TICK_S, SessionConfig, SessionConfigError, SessionErrors, load_session
from teleop.session.runner import run_session

__all__ = [
    "TICK_S",
    "SessionConfig",
    "SessionConfigError",
    "SessionErrors",
    "SimError",
    "load_session",
    "run_session",
]
