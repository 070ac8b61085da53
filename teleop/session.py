"""A simulated session from a YAML file: operator -> scaling -> controller -> slave -> sensors.

Cooperative (steady-hand) mode, one tick = 1 ms of simulated time, in this order:
  1. the operator's hand wrench from its target and the handle (tip) state of the last tick;
  2. the slave side steps: hand wrench on the handle, tissue force on the tip, physics, sensors;
  3. uForce scaling with limiting turns the sensed handle force and tip force into a tool twist;
  4. the constrained controller turns the twist into a joint increment, sent with servo_jp;
  5. every channel of the tick is written to the trace buffers.
Deterministic for a seed; runs as fast as it can unless `realtime`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from compliance.config import read_yaml
from scaling import ScalingConfig, ScalingConfigError, parse_scaling
from sims.config import SimConfig, parse_sim
from sims.errors import SimConfigError, SimError
from sims.membrane import PeelableMembrane
from sims.operator import HandParams, ScriptedOperator, parse_script
from teleop.controller import SolveStatus
from teleop.controller.config import ControllerConfig, ControllerConfigError, parse_controller
from teleop.trace import TraceRecorder

SessionErrors = (SimConfigError, ScalingConfigError, ControllerConfigError)


class SessionConfigError(ValueError):
    def __init__(self, file: str, key: str, value: object, expected: str) -> None:
        self.file, self.key = file, key
        super().__init__(f"{file}: {key}: got {value!r}, expected {expected}")


@dataclass(frozen=True)
class SessionConfig:
    name: str
    mode: str
    duration: float
    seed: int
    file: str
    sim: SimConfig
    scaling: ScalingConfig
    controller: ControllerConfig
    hand: HandParams
    script: list[Any]


def load_session(path: str | Path) -> SessionConfig:
    """Read and validate a session file; every error names the file and the key path."""
    file = str(path)
    document = read_yaml(path)
    sections = ("session", "sim", "scaling", "controller", "operator")
    if not isinstance(document, dict):
        raise SessionConfigError(file, "<top level>", document, f"a mapping with {', '.join(sections)}")
    for key in document:
        if key not in sections:
            raise SessionConfigError(file, key, key, f"one of the sections: {', '.join(sections)}")
    head = document.get("session") or {}
    if not isinstance(head, dict):
        raise SessionConfigError(file, "session", head, "a mapping")
    for key in head:
        if key not in ("name", "mode", "duration", "seed"):
            raise SessionConfigError(file, f"session.{key}", key, "one of: name, mode, duration, seed")
    mode = head.get("mode", "cooperative")
    if mode != "cooperative":
        raise SessionConfigError(
            file, "session.mode", mode, "cooperative (the teleoperated mode is not built yet)"
        )
    duration = head.get("duration", 10.0)
    if isinstance(duration, bool) or not isinstance(duration, int | float) or duration <= 0:
        raise SessionConfigError(file, "session.duration", duration, "seconds > 0")
    seed = head.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SessionConfigError(file, "session.seed", seed, "an integer >= 0")
    sim = parse_sim(document.get("sim") or {}, file)
    rate = 1.0 / sim.world.timestep
    scaling = parse_scaling(document.get("scaling") or {}, file, rate_hz=rate)
    if scaling.mode != mode:
        raise SessionConfigError(file, "scaling.mode", scaling.mode, f"the session's mode, {mode}")
    controller = parse_controller(document.get("controller") or {}, file)
    operator = document.get("operator") or {}
    if not isinstance(operator, dict) or "script" not in operator:
        raise SessionConfigError(file, "operator.script", None, "a list of segments (this key is required)")
    for key in operator:
        if key not in ("hand", "script"):
            raise SessionConfigError(file, f"operator.{key}", key, "one of: hand, script")
    from sims.config import read_params

    hand = read_params(HandParams, operator.get("hand"), file, "operator.hand")
    script = operator["script"]
    parse_script(script, file, np.zeros(3))  # validated here; placed at the tip when run
    return SessionConfig(
        name=head.get("name", Path(file).stem),
        mode=mode,
        duration=float(duration),
        seed=seed,
        file=file,
        sim=sim,
        scaling=scaling,
        controller=controller,
        hand=hand,
        script=script,
    )


def run_session(
    config: SessionConfig,
    trace_path: str | Path,
    *,
    seed: int | None = None,
    duration: float | None = None,
    realtime: bool = False,
    progress=None,
    limit: bool = True,
    record: dict | None = None,
) -> dict[str, Any]:
    """Run a session; returns its summary. The trace is written even if the run raises.

    `limit=False` runs the same session without tip-force limiting (for comparisons);
    `record`, when given, receives the in-memory channels (entity -> (ticks, k) array)."""
    seed = config.seed if seed is None else seed
    sim = config.sim if seed == config.sim.seed else SimConfig(**{**config.sim.__dict__, "seed": seed})
    dt = sim.world.timestep
    ticks = round((duration or config.duration) / dt)
    scaling = config.scaling if limit else ScalingConfig(**{**config.scaling.__dict__, "limit": None})
    slave = sim.build()
    robot, world = slave.robot, slave.world
    kinematics = robot.kinematics()
    controller, objectives, constraints = config.controller.build(kinematics.model, kinematics.tip_frame, dt)
    scaler = scaling.build()
    start_tip = robot.tip_point()
    operator = ScriptedOperator(
        parse_script(config.script, config.file, start_tip), start_tip, config.hand, seed, dt
    )

    trace = TraceRecorder(trace_path, ticks, dt, names=_SERIES_NAMES)
    ch = {name: trace.channel(name, width) for name, width in _CHANNELS.items()}
    if record is not None:
        record.update(ch)
    failures, tears_seen, peak, tick = 0, 0, 0.0, 0
    force_limit = scaling.limit.f_max if scaling.limit else np.nan
    previous_tip = start_tip.copy()
    q = robot.measured_jp()
    wall_start = time.perf_counter()
    membrane = slave.tissue if isinstance(slave.tissue, PeelableMembrane) else None
    try:
        for tick in range(ticks):
            tip = robot.tip_point()
            tip_velocity = (tip - previous_tip) / dt
            previous_tip = tip
            hand = operator.step(tip, tip_velocity)
            slave.handle_wrench_command = hand
            slave.step()
            handle_reading = np.concatenate((slave.handle_force_sensed, np.zeros(3)))
            if not np.all(np.isfinite(handle_reading)):
                handle_reading = np.zeros(6)  # a dropped handle sample: no intent this tick
            twist = scaler.step(handle_reading, slave.tip_force_sensed)
            solution = controller.step(q, objectives, {"tip": twist * dt}, constraints)
            if solution.status is not SolveStatus.OPTIMAL:
                failures += 1
                trace.event(tick, f"controller {solution.status.value}", "WARN")
            q = np.clip(q + solution.dq, robot.lower, robot.upper)
            robot.servo_jp(q)

            force = float(np.linalg.norm(slave.tissue_force))
            peak = max(peak, force)
            status = scaler.status
            ch["hand/wrench"][tick] = hand
            ch["tip/force_sensed"][tick] = slave.tip_force_sensed
            ch["tip/force_filtered"][tick] = status.filtered_force
            ch["tip/force_exact"][tick] = slave.tip_wrench[:3]
            ch["tissue/force"][tick] = slave.tissue_force
            ch["tip/position"][tick] = tip
            ch["tool/twist_command"][tick] = twist
            ch["scaling/limit_factors"][tick] = status.limit_factors
            ch["controller/solve_us"][tick] = solution.solve_us
            ch["controller/active_rows"][tick] = len(solution.active)
            ch["operator/target"][tick] = operator.target
            ch["scaling/force_limit"][tick] = force_limit
            if membrane is not None:
                ch["tissue/state"][tick] = (
                    membrane.peeled_length,
                    membrane.peeled_area,
                    membrane.tension,
                    membrane.tear_events,
                )
                if membrane.tear_events > tears_seen:
                    tears_seen = membrane.tear_events
                    trace.event(tick, f"membrane torn at {membrane.peak_tension * 1e3:.2f} mN", "ERROR")
            if progress is not None and tick % 500 == 0:
                progress(tick, ticks)
            if realtime:
                lag = (tick + 1) * dt - (time.perf_counter() - wall_start)
                if lag > 0:
                    time.sleep(lag)
        tick = ticks
    finally:
        wall = time.perf_counter() - wall_start
        trace.close(tick)
        world.close()
    limit_params = scaling.limit
    return {
        "session": config.name,
        "simulated_s": round(tick * dt, 6),
        "wall_s": round(wall, 3),
        "realtime_factor": round(tick * dt / wall, 2) if wall > 0 else None,
        "peak_tip_force_n": peak,
        "tip_force_limit_n": limit_params.f_max if limit_params else None,
        "tears": membrane.tear_events if membrane else 0,
        "peeled_length_m": membrane.peeled_length if membrane else 0.0,
        "controller_failures": failures,
        "safety_events": 0,
        "trace": str(trace.path),
    }


_CHANNELS = {
    "hand/wrench": 6,
    "tip/force_sensed": 3,
    "tip/force_filtered": 3,
    "tip/force_exact": 3,
    "tissue/force": 3,
    "tissue/state": 4,
    "tip/position": 3,
    "tool/twist_command": 6,
    "scaling/limit_factors": 3,
    "controller/solve_us": 1,
    "controller/active_rows": 1,
    "operator/target": 3,
    "scaling/force_limit": 1,
}
_SERIES_NAMES = {
    "hand/wrench": ["fx", "fy", "fz", "tx", "ty", "tz"],
    "tip/force_sensed": ["x", "y", "z"],
    "tip/force_filtered": ["x", "y", "z"],
    "tip/force_exact": ["x", "y", "z"],
    "tissue/force": ["x", "y", "z"],
    "tissue/state": ["peeled length [m]", "peeled area [m^2]", "tension [N]", "tears"],
}

__all__ = ["SessionConfigError", "SessionErrors", "SimError", "load_session", "run_session"]
