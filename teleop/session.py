"""A simulated session from a YAML file: operator -> scaling -> controller -> slave -> sensors.

One tick is 1 ms of simulated time. Three rates are configurable in the `session` section:
`physics_rate_hz` (1000 Hz times a whole number: that many physics steps per tick, the tissue
force and sensors updated at each), `master_loop_rate_hz` (the master loop and the scaling,
1000 Hz divided by a whole number; between cycles the device holds its last command and the
controller its last target) and `controller_rate_hz` (likewise; the servo setpoint moves
linearly to each new target over the physics steps of one controller period). The hand, the
operator script and the master device's dynamics run every tick. Cooperative (steady-hand)
mode, in this order:
  1. the operator's hand wrench from its target and the handle (tip) state of the last tick;
  2. the slave side steps: hand wrench on the handle, tissue force on the tip, physics, sensors;
  3. uForce scaling with limiting turns the sensed handle force and tip force into a tool twist;
  4. the constrained controller turns the twist into a joint increment, sent with servo_jp;
  5. every channel of the tick is written to the trace buffers.
Teleoperated mode: 1. the hand's wrench on the master, clutch and engage; 2. the master's
dynamics step; 3. the mapping gives the slave's desired pose; 4. teleop scaling gives the
feedback force and the limited slave velocity; 5. the controller and servo_jp; 6. the slave's
physics step and sensors; 7. the master loop: fixtures + feedback -> safety -> device; 8. trace.
Deterministic for a seed; runs as fast as it can unless `realtime`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import compliance
from compliance import FixtureSet
from compliance.config import read_yaml
from haptics import (
    Buttons,
    DeviceSpec,
    MasterDynamics,
    MasterLoop,
    SafetyLayer,
    SafetyParams,
    SimulatedMaster,
    device_spec,
)
from scaling import ScalingConfig, ScalingConfigError, parse_scaling
from sims.config import SimConfig, parse_sim, read_params
from sims.errors import SimConfigError, SimError
from sims.membrane import PeelableMembrane
from sims.operator import HandParams, ScriptedOperator, parse_script
from sims.world import WorldParams
from teleop.controller import CompiledCycle, SolveStatus
from teleop.controller.config import ControllerConfig, ControllerConfigError, parse_controller
from teleop.mapping import TeleopMapping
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
    teleop: TeleopSections | None = None
    control_every: int = 1  # ticks per controller cycle
    master_every: int = 1  # ticks per master-loop (and scaling) cycle
    physics_substeps: int = 1  # physics steps per tick


TICK_S = 0.001  # one session tick: 1 ms of simulated time
_SESSION_KEYS = (
    "name",
    "mode",
    "duration",
    "seed",
    "physics_rate_hz",
    "master_loop_rate_hz",
    "controller_rate_hz",
)


def _rate(head: dict, key: str, file: str) -> float | None:
    value = head.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise SessionConfigError(file, f"session.{key}", value, "a rate > 0 (Hz)")
    return float(value)


def _whole(ratio: float) -> int | None:
    """`ratio` as a whole number >= 1, or None when it is not one."""
    count = round(ratio)
    return count if count >= 1 and abs(ratio - count) <= 1e-9 else None


def _ticks_per_cycle(head: dict, key: str, file: str) -> int:
    """A loop slower than (or as fast as) the 1 kHz tick: 1000 Hz divided by a whole number."""
    rate = _rate(head, key, file)
    if rate is None:
        return 1
    every = _whole(1.0 / (rate * TICK_S))
    if every is None:
        raise SessionConfigError(
            file, f"session.{key}", rate, "1000 Hz (the tick rate) divided by a whole number: 1000, 500..."
        )
    return every


def _physics_substeps(head: dict, sim: SimConfig, file: str) -> int:
    """Physics at the tick rate or faster: a whole number of physics steps per 1 ms tick, from
    `session.physics_rate_hz` or else from `sim.world.timestep`."""
    rate = _rate(head, "physics_rate_hz", file)
    timestep = sim.world.timestep
    if rate is None:
        steps = _whole(TICK_S / timestep)
        if steps is None:
            raise SessionConfigError(
                file,
                "sim.world.timestep",
                timestep,
                "1 ms (the tick) divided by a whole number, or set session.physics_rate_hz",
            )
        return steps
    steps = _whole(rate * TICK_S)
    if steps is None:
        raise SessionConfigError(
            file, "session.physics_rate_hz", rate, "a whole multiple of 1000 Hz (the tick rate): 2000..."
        )
    # The rate decides; a timestep given beside it (not the default) must agree with it.
    if abs(timestep - TICK_S / steps) > 1e-12 and abs(timestep - WorldParams().timestep) > 1e-12:
        raise SessionConfigError(
            file, "sim.world.timestep", timestep, f"{TICK_S / steps:g} s (1 / session.physics_rate_hz)"
        )
    return steps


@dataclass(frozen=True)
class TeleopSections:
    device: DeviceSpec
    dynamics: MasterDynamics
    safety: SafetyParams
    scale: float
    fixtures: FixtureSet | None
    kept_updated: tuple[str, ...]
    updater_stall: tuple[float, float] | None


def _teleop_sections(document: dict, file: str) -> TeleopSections:
    master = document.get("master") or {}
    if not isinstance(master, dict):
        raise SessionConfigError(file, "master", master, "a mapping")
    for key in master:
        if key not in ("device", "dynamics", "safety"):
            raise SessionConfigError(file, f"master.{key}", key, "one of: device, dynamics, safety")
    try:
        device = device_spec(master.get("device", "Touch"))
    except ValueError as exc:
        raise SessionConfigError(
            file, "master.device", master.get("device"), str(exc).split(": ", 1)[-1]
        ) from exc
    dynamics = _dataclass(MasterDynamics, master.get("dynamics"), file, "master.dynamics")
    safety = _dataclass(SafetyParams, master.get("safety"), file, "master.safety")
    mapping = document.get("mapping") or {}
    if not isinstance(mapping, dict) or any(key != "scale" for key in mapping):
        raise SessionConfigError(file, "mapping", mapping, "a mapping with only: scale")
    scale = mapping.get("scale", 0.2)
    if isinstance(scale, bool) or not isinstance(scale, int | float) or scale <= 0:
        raise SessionConfigError(file, "mapping.scale", scale, "a number > 0")
    fixtures_section = document.get("fixtures")
    fixtures, kept, stall = None, (), None
    if fixtures_section is not None:
        if not isinstance(fixtures_section, dict) or "file" not in fixtures_section:
            raise SessionConfigError(
                file, "fixtures.file", None, "a fixture file path (relative to the session)"
            )
        for key in fixtures_section:
            if key not in ("file", "kept_updated", "updater_stall"):
                raise SessionConfigError(
                    file, f"fixtures.{key}", key, "one of: file, kept_updated, updater_stall"
                )
        path = Path(file).parent / str(fixtures_section["file"])
        if not path.is_file():
            raise SessionConfigError(
                file, "fixtures.file", fixtures_section["file"], f"an existing file (looked for {path})"
            )
        fixtures = compliance.load(path)
        kept = tuple(fixtures_section.get("kept_updated", []))
        for name in kept:
            if name not in fixtures.names:
                raise SessionConfigError(
                    file, "fixtures.kept_updated", name, f"one of the fixtures {list(fixtures.names)}"
                )
        if fixtures_section.get("updater_stall") is not None:
            window = fixtures_section["updater_stall"]
            if (
                not isinstance(window, list)
                or len(window) != 2
                or not all(isinstance(v, int | float) for v in window)
            ):
                raise SessionConfigError(file, "fixtures.updater_stall", window, "[start, end] in seconds")
            stall = (float(window[0]), float(window[1]))
    return TeleopSections(device, dynamics, safety, float(scale), fixtures, kept, stall)


def _dataclass(cls: type, data: object, file: str, key: str) -> Any:
    if data is None:
        return cls()
    if not isinstance(data, dict):
        raise SessionConfigError(file, key, data, "a mapping")
    names = {f.name for f in dataclasses.fields(cls)}
    for name in data:
        if name not in names:
            raise SessionConfigError(
                file, f"{key}.{name}", name, f"one of the keys: {', '.join(sorted(names))}"
            )
    try:
        return cls(**data)
    except (ValueError, TypeError) as exc:
        raise SessionConfigError(file, key, data, str(exc)) from exc


def load_session(path: str | Path) -> SessionConfig:
    """Read and validate a session file; every error names the file and the key path."""
    file = str(path)
    document = read_yaml(path)
    sections = ("session", "sim", "scaling", "controller", "operator", "master", "mapping", "fixtures")
    if not isinstance(document, dict):
        raise SessionConfigError(file, "<top level>", document, f"a mapping with {', '.join(sections)}")
    for key in document:
        if key not in sections:
            raise SessionConfigError(file, key, key, f"one of the sections: {', '.join(sections)}")
    head = document.get("session") or {}
    if not isinstance(head, dict):
        raise SessionConfigError(file, "session", head, "a mapping")
    for key in head:
        if key not in _SESSION_KEYS:
            raise SessionConfigError(file, f"session.{key}", key, f"one of: {', '.join(_SESSION_KEYS)}")
    mode = head.get("mode", "cooperative")
    if mode not in ("cooperative", "teleop"):
        raise SessionConfigError(file, "session.mode", mode, "cooperative or teleop")
    duration = head.get("duration", 10.0)
    if isinstance(duration, bool) or not isinstance(duration, int | float) or duration <= 0:
        raise SessionConfigError(file, "session.duration", duration, "seconds > 0")
    seed = head.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SessionConfigError(file, "session.seed", seed, "an integer >= 0")
    sim = parse_sim(document.get("sim") or {}, file)
    substeps = _physics_substeps(head, sim, file)
    if sim.world.timestep != TICK_S / substeps:
        sim = dataclasses.replace(sim, world=dataclasses.replace(sim.world, timestep=TICK_S / substeps))
    master_every = _ticks_per_cycle(head, "master_loop_rate_hz", file)
    control_every = _ticks_per_cycle(head, "controller_rate_hz", file)
    scaling = parse_scaling(document.get("scaling") or {}, file, rate_hz=1.0 / (TICK_S * master_every))
    if scaling.mode != mode:
        raise SessionConfigError(file, "scaling.mode", scaling.mode, f"the session's mode, {mode}")
    controller = parse_controller(document.get("controller") or {}, file)
    needs = controller.needs_phantom()
    phantom_kind = sim.phantom["kind"] if sim.phantom else None
    if "phantom_wire" in needs and phantom_kind != "skull":
        raise SessionConfigError(
            file, "sim.phantom.kind", phantom_kind, "skull: a phantom_wire constraint follows its wire"
        )
    if "phantom_boundary" in needs and phantom_kind is None:
        raise SessionConfigError(
            file, "sim.phantom", None, "a phantom: a phantom_boundary constraint needs its mesh"
        )
    operator = document.get("operator") or {}
    if not isinstance(operator, dict) or "script" not in operator:
        raise SessionConfigError(file, "operator.script", None, "a list of segments (this key is required)")
    for key in operator:
        if key not in ("hand", "script"):
            raise SessionConfigError(file, f"operator.{key}", key, "one of: hand, script")

    hand = read_params(HandParams, operator.get("hand"), file, "operator.hand")
    script = operator["script"]
    parse_script(script, file, np.zeros(3))  # validated here; placed at the tip when run
    teleop = _teleop_sections(document, file) if mode == "teleop" else None
    return SessionConfig(
        teleop=teleop,
        name=head.get("name", Path(file).stem),
        mode=mode,
        duration=float(duration),
        seed=seed,
        control_every=control_every,
        master_every=master_every,
        physics_substeps=substeps,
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
    sim = config.sim if seed == config.sim.seed else dataclasses.replace(config.sim, seed=seed)
    dt = TICK_S
    ticks = round((duration or config.duration) / dt)
    master_every, substeps = config.master_every, config.physics_substeps
    servo_steps = config.control_every * substeps  # physics steps per controller cycle
    scaling = config.scaling if limit else dataclasses.replace(config.scaling, limit=None)
    slave = sim.build()
    robot, world = slave.robot, slave.world
    kinematics = robot.kinematics()
    control_every = config.control_every
    control_dt = dt * control_every
    controller, objectives, constraints = config.controller.build(
        kinematics.model,
        kinematics.tip_frame,
        control_dt,
        sim.phantom_geometry() if config.controller.needs_phantom() else None,
    )
    cycle = CompiledCycle(controller, objectives, constraints) if controller.solver == "daqp" else None
    scaler = scaling.build()
    teleop = config.teleop
    if teleop is not None:
        master = SimulatedMaster(teleop.device, teleop.dynamics, dt)
        master.enable()
        safety = SafetyLayer(teleop.device, teleop.safety, dt)
        fixtures = teleop.fixtures or FixtureSet([])
        master_loop = MasterLoop(master, fixtures, safety, teleop.kept_updated)
        mapping = TeleopMapping(teleop.scale)
        hand_start = master.measured_cp()[0]
    else:
        hand_start = robot.tip_point()
    operator = ScriptedOperator(
        parse_script(config.script, config.file, hand_start), hand_start, config.hand, seed, dt
    )

    widths = dict(_TELEOP_CHANNELS) if teleop is not None else {}
    widths["scaling/force_limit"] = 1
    fixture_count = len(teleop.fixtures) if teleop is not None and teleop.fixtures is not None else 0
    if fixture_count:
        widths["fixtures/remaining_cycles"] = widths["fixtures/enabled"] = fixture_count
        names = {
            **_SERIES_NAMES,
            "fixtures/remaining_cycles": list(teleop.fixtures.names),
            "fixtures/enabled": list(teleop.fixtures.names),
        }
    else:
        names = _SERIES_NAMES
    trace = TraceRecorder(trace_path, ticks, dt, names=names)
    # The channels every tick writes share one buffer: one row assignment per tick.
    frame = trace.frame(_FRAME)
    ch = {name: trace.channel(name, width) for name, width in widths.items()}
    if record is not None:
        record.update(trace.channels)
    failures, tears_seen, tick = 0, 0, 0
    force_limit = scaling.limit.f_max if scaling.limit else np.nan
    previous_tip = robot.tip_xyz()
    q = robot.measured_jp()
    clock = time.perf_counter
    operator_s = master_loop_s = controller_s = physics_s = trace_s = 0.0
    wall_start = time.perf_counter()
    membrane = slave.tissue if isinstance(slave.tissue, PeelableMembrane) else None
    contact = None if membrane is not None or not hasattr(slave.tissue, "depth") else slave.tissue
    tissue_state = _NO_TISSUE_STATE
    pressed = (False, True)  # the device's buttons: clutch, operator present
    target_tip = np.zeros(6)  # the tip target (twist x dt), updated in place
    target: dict[str, np.ndarray] = {"tip": target_tip}
    twist_values: list[float] = [0.0] * 6
    status_code = 0.0
    optimal = SolveStatus.OPTIMAL
    rate = 1.0 / dt
    try:
        for tick in range(ticks):
            tip_xyz = robot.tip_xyz()
            (x, y, z), (px, py, pz) = tip_xyz, previous_tip
            tip_velocity = ((x - px) * rate, (y - py) * rate, (z - pz) * rate)
            previous_tip = tip_xyz
            master_tick = tick % master_every == 0
            mark = clock()
            if teleop is None:
                # Cooperative: the hand holds the tool; its force, sensed at the handle, drives it.
                hand = operator.step(tip_xyz, tip_velocity)
                slave.handle_wrench_command = hand
                now = clock()
                operator_s += now - mark
                for _ in range(substeps):
                    slave.step()
                mark = clock()
                physics_s += mark - now
                if master_tick:
                    hx, hy, hz = slave.handle_force_sensed
                    if not math.isfinite(hx + hy + hz):
                        hx = hy = hz = 0.0  # a dropped handle sample: no intent this tick
                    twist = scaler.step((hx, hy, hz, 0.0, 0.0, 0.0), slave.tip_force_sensed)
                    np.multiply(twist, control_dt, out=target_tip)
                    twist_values = twist.tolist()
                now = clock()
                master_loop_s += now - mark
            else:
                # Teleoperation: the hand moves the master; the slave follows the mapped pose.
                tip, tip_rotation = robot.measured_cp()
                master_position, master_rotation = master.measured_cp()
                master_velocity, _ = master.measured_cv()
                hand = operator.step(master_position, master_velocity)
                buttons = (operator.clutch, operator.holding)
                if buttons != pressed:  # the hand's clutch, and its presence on the handle
                    master.set_buttons(Buttons(clutch=buttons[0], operator_present=buttons[1]))
                    pressed = buttons
                now = clock()
                operator_s += now - mark
                mark = now
                clutch = master.buttons().clutch  # the device's button, as with a real master
                if clutch and mapping.engaged:
                    mapping.disengage()
                    trace.event(tick, "clutch pressed: slave holds")
                elif not clutch and not mapping.engaged:
                    mapping.engage(master_position, master_rotation, tip, tip_rotation)
                    trace.event(tick, "engaged: start poses captured")
                master.step(np.asarray(hand))
                master_position, master_rotation = master.measured_cp()
                desired_position, desired_rotation = mapping.desired(master_position, master_rotation)
                if master_tick:
                    motion = desired_position - tip
                    feedback, limited_velocity = scaler.step(
                        motion / control_dt, slave.tip_force_sensed, np.eye(3)
                    )
                    rotation = pin.log3(desired_rotation @ tip_rotation.T)
                    target["tip"] = np.concatenate((limited_velocity * control_dt, rotation))
                    twist_values = [*limited_velocity.tolist(), *(rotation / control_dt).tolist()]
                now = clock()
                master_loop_s += now - mark
            control_tick = tick % control_every == 0
            if control_tick:
                if cycle is not None:
                    solution = cycle.step(q, target)
                else:
                    solution = controller.step(q, objectives, target, constraints)
                if solution.status is optimal:
                    status_code = 0.0
                else:
                    status_code = _STATUS_CODE[solution.status]
                    failures += 1
                    trace.event(tick, f"controller {solution.status.value}", "WARN")
            mark = clock()
            controller_s += mark - now
            if control_tick:  # between controller cycles the servos hold their last target
                # The joint bounds of the QP keep q within the limits (the robot checks it).
                # The setpoint moves linearly over the physics steps of the controller period.
                q = q + solution.dq
                robot.interpolate_jp(q, servo_steps)
            if teleop is not None:
                for _ in range(substeps):
                    slave.step()
            now = clock()
            physics_s += now - mark
            if teleop is not None:
                if master_tick:  # between cycles the device holds its last command
                    stall = teleop.updater_stall
                    alive = stall is None or not (stall[0] <= tick * dt < stall[1])
                    command = master_loop.step(tick, feedback, alive)
                mark = clock()
                master_loop_s += mark - now
                now = mark
                ch["master/position"][tick] = master_position
                ch["master/command_before_safety"][tick] = master_loop.command_before_safety
                ch["master/command_after_safety"][tick] = command
                ch["master/fixture_wrench"][tick] = master_loop.fixture_wrench
                ch["master/feedback_force"][tick] = feedback
                ch["mapping/engaged"][tick] = float(mapping.engaged)
                if fixture_count:
                    ch["fixtures/remaining_cycles"][tick] = [
                        np.nan if f.remaining_cycles is None else f.remaining_cycles for f in fixtures
                    ]
                    ch["fixtures/enabled"][tick] = [fixtures.is_enabled(name) for name in fixtures.names]
                ch["master/rotation_xyzw"][tick] = pin.Quaternion(master_rotation).coeffs()
                ch["slave/desired_position"][tick] = desired_position

            if membrane is not None:
                tissue_state = (
                    membrane.peeled_length,
                    membrane.peeled_area,
                    membrane.tension,
                    membrane.tear_events,
                )
                if membrane.tear_events > tears_seen:
                    tears_seen = membrane.tear_events
                    trace.event(tick, f"membrane torn at {membrane.peak_tension * 1e3:.2f} mN", "ERROR")
            elif contact is not None:
                tissue_state = (contact.depth, 0.0, contact.force_magnitude, 0.0)
            status = scaler.status
            exact = slave.tip_wrench
            # In the order of _FRAME.
            frame[tick] = (
                *hand,
                *slave.tip_force_sensed,
                *status.filtered_force,
                exact[0],
                exact[1],
                exact[2],
                *slave.tissue_force,
                *tissue_state,
                *tip_xyz,
                *robot.tip_quaternion(),
                status_code,
                solution.max_slack,
                *twist_values,
                *status.limit_factors,
                solution.solve_us,
                len(solution.active_rows),
                *operator.target_xyz,
            )
            trace_s += clock() - now
            if progress is not None and tick % 500 == 0:
                progress(tick, ticks)
            if realtime:
                lag = (tick + 1) * dt - (time.perf_counter() - wall_start)
                if lag > 0:
                    time.sleep(lag)
        tick = ticks
    finally:
        wall = time.perf_counter() - wall_start
        ch["scaling/force_limit"][:tick] = force_limit  # constant: written once
        forces = trace.channels["tissue/force"][:tick]
        peak = float(np.sqrt(np.einsum("ij,ij->i", forces, forces)).max()) if tick else 0.0
        safety_events = 0
        if teleop is not None:
            for event in safety.events:
                trace.event(event.tick, f"safety {event.kind} ({event.value:.4g})", "WARN")
            safety_events = len(safety.events)
        trace.close(tick)
        physics_steps = world.steps
        world.close()
    limit_params = scaling.limit
    split = {
        "operator": operator_s,
        "master_loop": master_loop_s,
        "controller": controller_s,
        "physics": physics_s,
        "trace": trace_s,
    }
    return {
        "session": config.name,
        "mode": config.mode,
        "simulated_s": round(tick * dt, 6),
        "wall_s": round(wall, 3),
        "realtime_factor": round(tick * dt / wall, 2) if wall > 0 else None,
        "peak_tip_force_n": peak,
        "tip_force_limit_n": limit_params.f_max if limit_params else None,
        "tears": membrane.tear_events if membrane else 0,
        "peeled_length_m": membrane.peeled_length if membrane else 0.0,
        "controller_failures": failures,
        "physics_steps": physics_steps,
        "master_loop_cycles": -(-tick // master_every),
        "controller_cycles": -(-tick // control_every),
        "safety_events": safety_events,
        "trace": str(trace.path),
        "split_us": {stage: round(total / max(tick, 1) * 1e6, 1) for stage, total in split.items()},
    }


_TELEOP_CHANNELS = {
    "master/position": 3,
    "master/command_before_safety": 6,
    "master/command_after_safety": 6,
    "master/fixture_wrench": 6,
    "master/feedback_force": 3,
    "mapping/engaged": 1,
    "master/rotation_xyzw": 4,
    "slave/desired_position": 3,
}
# The channels written every tick, in the order the loop builds their row.
_FRAME = (
    ("hand/wrench", 6),
    ("tip/force_sensed", 3),
    ("tip/force_filtered", 3),
    ("tip/force_exact", 3),
    ("tissue/force", 3),
    ("tissue/state", 4),
    ("tip/position", 3),
    ("tip/rotation_xyzw", 4),
    ("controller/status", 1),
    ("controller/max_slack", 1),
    ("tool/twist_command", 6),
    ("scaling/limit_factors", 3),
    ("controller/solve_us", 1),
    ("controller/active_rows", 1),
    ("operator/target", 3),
)
_NO_TISSUE_STATE = (math.nan,) * 4
_STATUS_CODE = {SolveStatus.OPTIMAL: 0.0, SolveStatus.RELAXED: 1.0, SolveStatus.HELD: 2.0}
_SERIES_NAMES = {
    "hand/wrench": ["fx", "fy", "fz", "tx", "ty", "tz"],
    "tip/force_sensed": ["x", "y", "z"],
    "tip/force_filtered": ["x", "y", "z"],
    "tip/force_exact": ["x", "y", "z"],
    "tissue/force": ["x", "y", "z"],
    "tissue/state": ["peeled length [m]", "peeled area [m^2]", "tension [N]", "tears"],
}

__all__ = ["SessionConfigError", "SessionErrors", "SimError", "load_session", "run_session"]
