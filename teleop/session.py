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
Deterministic for a seed; runs as fast as it can unless `realtime`. The file is read and
validated by `teleop.session_config.load_session` (re-exported here).
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from compliance import FixtureSet
from haptics import Buttons, MasterLoop, SafetyLayer, SimulatedMaster
from sims.errors import SimError
from sims.membrane import PeelableMembrane
from sims.operator import ScriptedOperator, parse_script
from teleop.controller import CompiledCycle, SolveStatus
from teleop.mapping import TeleopMapping
from teleop.session_config import TICK_S, SessionConfig, SessionConfigError, SessionErrors, load_session
from teleop.trace import TraceRecorder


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
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed: got {seed!r}, expected an integer >= 0")
    if duration is not None and not 0 < duration < math.inf:
        raise ValueError(f"duration: got {duration!r}, expected finite seconds > 0")
    sim = config.sim if seed == config.sim.seed else dataclasses.replace(config.sim, seed=seed)
    dt = TICK_S
    ticks = round((duration or config.duration) / dt)
    master_every, substeps = config.master_every, config.physics_substeps
    servo_steps = config.control_every * substeps  # physics steps per controller cycle
    scaling = config.scaling if limit else dataclasses.replace(config.scaling, limit=None)
    teleop = config.teleop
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
    trace = TraceRecorder(trace_path, ticks, dt, names=names)  # first: it checks the path
    # The channels every tick writes share one buffer: one row assignment per tick.
    frame = trace.frame(_FRAME)
    ch = {name: trace.channel(name, width) for name, width in widths.items()}
    slave = None
    try:  # the set-up: a failure leaves a trace with the error and no PyBullet client behind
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
    except BaseException as exc:
        trace.event(0, f"set-up failed: {type(exc).__name__}: {exc}", "ERROR")
        trace.close(0)
        if slave is not None:
            slave.world.close()
        raise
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
            # The tip pose this tick's decisions use (and the trace records): before physics.
            tip_xyz, tip_quaternion = robot.tip_xyz(), robot.tip_quaternion()
            master_tick = tick % master_every == 0
            mark = clock()
            if teleop is None:
                # Cooperative: the hand holds the tool; its force, sensed at the handle, drives it.
                (x, y, z), (px, py, pz) = tip_xyz, previous_tip
                tip_velocity = ((x - px) * rate, (y - py) * rate, (z - pz) * rate)
                previous_tip = tip_xyz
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
                *tip_quaternion,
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

__all__ = [
    "TICK_S",
    "SessionConfig",
    "SessionConfigError",
    "SessionErrors",
    "SimError",
    "load_session",
    "run_session",
]
