"""A session file, read and validated: the `session` section (mode, duration, seed, the loop
rates), and the `sim`, `scaling`, `controller`, `operator`, `master`, `mapping`, `fixtures`,
`freehand` and `faults` sections through their packages' parsers. Every error names the file and
the key path. The mode decides which sections a file may have (`_MODE_SECTIONS`): a freehand
session (docs/freehand.md) has no robot, so no scaling, controller or teleoperation sections.

One tick is 1 ms of simulated time (`TICK_S`); the rates are whole multiples (physics) or
whole divisors (master loop, controller) of the tick rate. They are read first and passed, as
`core.config.Rates`, to every parser that turns seconds into cycles.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path

import compliance
from compliance import FixtureSet
from core import schema as js
from core.config import DEFAULT_RATES, TICK_S, ConfigError, Rates, Reader, read_yaml
from haptics import DEVICE_SPECS, DeviceSpec, MasterDynamics, PassivityParams, SafetyParams, device_spec
from scaling import ScalingConfig, parse_scaling
from scaling.config import schema as scaling_schema
from sims.config import SimConfig, parse_sim
from sims.config import schema as sim_schema
from sims.grip import GripParams
from sims.operator import HandParams, Script, read_script, script_schema
from sims.subjects import MAX_SUBJECT, subject_hand
from sims.world import WorldParams
from teleop import fault_schedule
from teleop.controller import config as controller_config
from teleop.controller.config import ControllerConfig, parse_controller
from teleop.fault_schedule import FaultWindow, parse_faults
from teleop.mapping import MappingParams
from teleop.task import config as task_config
from teleop.task.config import TaskConfig, parse_task

# The names the session's errors have had: all the project's one config error.
SessionConfigError = ConfigError
SessionErrors = (ConfigError,)

_SESSION_KEYS = (
    "name",
    "mode",
    "duration",
    "seed",
    "physics_rate_hz",
    "master_loop_rate_hz",
    "controller_rate_hz",
    "trace_chunk_s",
)
_SECTIONS = (
    "session",
    "sim",
    "scaling",
    "controller",
    "operator",
    "master",
    "mapping",
    "fixtures",
    "freehand",
    "task",
    "faults",
)
MODES = ("cooperative", "teleop", "freehand")
_TELEOP_ONLY = ("master", "mapping", "fixtures")
# The sections a mode has no use for, and why: refused, not run on defaults or ignored.
_MODE_SECTIONS = {
    "cooperative": {
        **{s: "it is teleoperation's" for s in _TELEOP_ONLY},
        "freehand": "it is freehand mode's",
    },
    "teleop": {"freehand": "it is freehand mode's", "task": "a task sequence is cooperative mode's"},
    "freehand": {
        "scaling": "no robot scales the hand's force",
        "controller": "no robot, no controller",
        **{s: "it is teleoperation's" for s in _TELEOP_ONLY},
        "task": "a task sequence of fixtures needs a robot",
    },
}
# sim keys a freehand session has no robot for (sim.robot keeps `tool`, the instrument)
_NO_ROBOT = ("kind", "q", "max_tip_speed", "max_tip_angular_speed")
WIRE_OFFSET = 0.003  # m: the task path over the skull's wire by default (a phantom_wire's default)
MAX_WIRE_OFFSET = 0.05  # m: farther out is a typo (the skull is 0.1 m across)
# The longest run a session may ask for (s): one day. Memory does not grow with the duration
# (the trace is written a chunk at a time); the bound keeps a typo (a duration in ms) from
# starting a run of years, and the trace file of a day's peel is about 70 GB.
MAX_DURATION_S = 86400.0
# The trace is written at least this often (s of simulated time); a session may ask for less.
TRACE_CHUNK_S = 0.25
MAX_TRACE_CHUNK_S = 10.0  # the rings hold a chunk: 10 s of the peel's channels is about 15 MB
# A session's name names its default trace file (out/<name>.rrd): letters, digits, - _ . only.
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")


@dataclass(frozen=True)
class TeleopSections:
    device: DeviceSpec
    dynamics: MasterDynamics
    safety: SafetyParams
    mapping: MappingParams
    passivity: PassivityParams
    fixtures: FixtureSet | None
    kept_updated: tuple[str, ...]
    updater_stall: tuple[float, float] | None  # s: [start, end) the fixtures' updater stalls


@dataclass(frozen=True)
class FreehandSections:
    """Freehand mode's section: the grip (sims/grip.py) and the task path, the skull wire
    `wire_offset` m outward (None: no task path; docs/freehand.md)."""

    grip: GripParams
    wire_offset: float | None


@dataclass(frozen=True)
class SessionConfig:
    name: str
    mode: str
    duration: float
    seed: int
    file: str
    sim: SimConfig
    scaling: ScalingConfig | None  # None: no robot (freehand)
    controller: ControllerConfig | None  # None: no robot (freehand)
    hand: HandParams
    script: Script  # parsed once; placed at the start point when the session is built
    subject: int | None = None  # operator.subject: the hand's drawn parameters (sims/subjects.py)
    teleop: TeleopSections | None = None
    freehand: FreehandSections | None = None
    trace_chunk_ticks: int = round(TRACE_CHUNK_S / TICK_S)  # ticks between trace writes
    control_every: int = 1  # ticks per controller cycle
    master_every: int = 1  # ticks per master-loop (and scaling) cycle
    physics_substeps: int = 1  # physics steps per tick
    faults: tuple[FaultWindow, ...] = ()  # injected on a schedule
    rates: Rates = DEFAULT_RATES
    task: TaskConfig | None = None  # a task sequence of fixtures (cooperative: teleop/task/)

    @property
    def pipeline(self) -> str:
        """The pipeline that runs the session (teleop.session.runner.PIPELINES): the mode's, or
        the task's in cooperative mode with a task sequence."""
        return "cooperative_task" if self.task is not None else self.mode

    @property
    def limit(self):
        """The file's tip-force limit (`scaling.limit`; None without one, or without scaling)."""
        return None if self.scaling is None else self.scaling.limit


def _rate(reader: Reader, head: dict, name: str) -> float | None:
    value = head.get(name)
    return None if value is None else reader.number(value, f"session.{name}", positive=True, unit="Hz")


def _whole(ratio: float) -> int | None:
    """`ratio` as a whole number >= 1, or None when it is not one."""
    count = round(ratio)
    return count if count >= 1 and abs(ratio - count) <= 1e-9 else None


def _ticks_per_cycle(reader: Reader, head: dict, name: str) -> int:
    """A loop slower than (or as fast as) the 1 kHz tick: 1000 Hz divided by a whole number."""
    rate = _rate(reader, head, name)
    if rate is None:
        return 1
    every = _whole(1.0 / (rate * TICK_S))
    if every is None:
        raise reader.fail(
            f"session.{name}", rate, "1000 Hz (the tick rate) divided by a whole number: 1000, 500..."
        )
    return every


def _physics_substeps(reader: Reader, head: dict, sim: SimConfig) -> int:
    """Physics at the tick rate or faster: a whole number of physics steps per 1 ms tick, from
    `session.physics_rate_hz` or else from `sim.world.timestep`."""
    rate = _rate(reader, head, "physics_rate_hz")
    timestep = sim.world.timestep
    if rate is None:
        steps = _whole(TICK_S / timestep)
        if steps is None:
            raise reader.fail(
                "sim.world.timestep",
                timestep,
                "1 ms (the tick) divided by a whole number, or set session.physics_rate_hz",
            )
        return steps
    steps = _whole(rate * TICK_S)
    if steps is None:
        raise reader.fail(
            "session.physics_rate_hz", rate, "a whole multiple of 1000 Hz (the tick rate): 2000..."
        )
    # The rate decides; a timestep given beside it (not the default) must agree with it.
    if abs(timestep - TICK_S / steps) > 1e-12 and abs(timestep - WorldParams().timestep) > 1e-12:
        raise reader.fail(
            "sim.world.timestep", timestep, f"{TICK_S / steps:g} s (1 / session.physics_rate_hz)"
        )
    return steps


def _fixtures(
    reader: Reader, section: object, rates: Rates
) -> tuple[FixtureSet | None, tuple[str, ...], tuple[float, float] | None]:
    """The `fixtures:` section: the fixture file (timeouts in master-loop cycles), the names
    an updater keeps armed, and the window (s) in which that updater stalls."""
    if section is None:
        return None, (), None
    table = reader.mapping(section, "fixtures", ("file",), ("kept_updated", "updater_stall"))
    path = reader.path(table["file"], "fixtures.file")
    try:
        # A file outside the session's folder is named in errors, its contents never shown.
        fixtures = compliance.load(path, rates, reveal=reader.inside(path))
    except ConfigError as exc:
        raise reader.fail("fixtures.file", table["file"], f"a valid fixture file ({exc})") from exc
    kept = reader.strings(table.get("kept_updated", []), "fixtures.kept_updated")
    for index, name in enumerate(kept):
        if name not in fixtures.names:
            raise reader.fail(
                f"fixtures.kept_updated[{index}]", name, f"one of the fixtures {list(fixtures.names)}"
            )
    stall = table.get("updater_stall")
    return fixtures, kept, None if stall is None else reader.interval(stall, "fixtures.updater_stall")


def _teleop_sections(reader: Reader, document: dict, rates: Rates) -> TeleopSections:
    master = reader.mapping(
        document.get("master"),
        "master",
        (),
        ("device", "dynamics", "safety", "passivity"),
        none_is_empty=True,
    )
    device = reader.enum(master.get("device", "Touch"), "master.device", tuple(DEVICE_SPECS))
    fixtures, kept, stall = _fixtures(reader, document.get("fixtures"), rates)
    return TeleopSections(
        device_spec(device),
        reader.params(MasterDynamics, master.get("dynamics"), "master.dynamics"),
        reader.params(SafetyParams, master.get("safety"), "master.safety"),
        reader.params(MappingParams, document.get("mapping"), "mapping"),
        reader.params(PassivityParams, master.get("passivity"), "master.passivity"),
        fixtures,
        kept,
        stall,
    )


def load_session(path: str | Path, *, admit: bool = True) -> SessionConfig:
    """Read and validate a session file; every error names the file and the key path. With
    `admit` (the default) a configuration the run could not honour is refused too
    (`teleop.admission`)."""
    return load_session_document(read_yaml(path), str(path), admit=admit)


def load_session_document(document: object, file: str | Path, *, admit: bool = True) -> SessionConfig:
    """Validate a session document already in memory (a study's base session with its overrides)
    as if it were the file `file`: relative references resolve from `file`'s folder and every
    error names `file` and the key path. `admit` as in `load_session`. The document is not
    modified."""
    config = _parse_session(document, str(file))
    if admit:
        from teleop.admission import admit as check  # admission reads SessionConfig

        check(config)
    return config


def _head(reader: Reader, document: dict) -> tuple[dict, str, float, int]:
    """The `session` section: (the mapping, mode, duration s, seed)."""
    head = reader.mapping(document.get("session"), "session", (), _SESSION_KEYS, none_is_empty=True)
    mode = reader.enum(head.get("mode", "cooperative"), "session.mode", MODES)
    duration = reader.seconds(head.get("duration", 10.0), "session.duration", positive=True)
    if duration > MAX_DURATION_S:
        raise reader.fail("session.duration", duration, f"at most {MAX_DURATION_S:g} s (one day)")
    seed = reader.integer(head.get("seed", 0), "session.seed", minimum=0)
    return head, mode, duration, seed


def _name(reader: Reader, head: dict, file: str) -> str:
    """The session's name (default: the file's stem), fit to name its trace file."""
    name = reader.string(head.get("name", Path(file).stem), "session.name")
    if not _NAME.fullmatch(name):
        raise reader.fail("session.name", name, "letters, digits, '-', '_' and '.' (at most 100)")
    return name


def _sections(reader: Reader, document: object, mode: str) -> dict:
    """The document's sections, each a mapping (null: empty); a fixture file, or a section the
    mode has no use for (`_MODE_SECTIONS`, even null), is refused, not run on defaults."""
    if isinstance(document, dict) and isinstance(document.get("fixtures"), list):
        raise reader.fail(
            "fixtures", "[...]", "a session file: this is a fixture file (name it in fixtures.file)"
        )
    if not isinstance(document, dict):
        raise reader.fail("<top level>", document, f"a mapping with {', '.join(_SECTIONS)}")
    reader.mapping(document, "", (), _SECTIONS)
    for section in _SECTIONS[:-1]:  # all but faults, a list its own reader checks
        value = document.get(section)
        if value is not None and not isinstance(value, dict):
            raise reader.fail(section, value, "a mapping")
    # (an unknown mode is refused by the session section's reader)
    for section, why in (_MODE_SECTIONS[mode] if mode in MODES else {}).items():
        if section in document:
            raise reader.fail(section, "{...}", f"no {section} section: {why}, the mode is {mode}")
    return {section: document.get(section) or {} for section in _SECTIONS}


def _check_phantom_needs(reader: Reader, controller: ControllerConfig, sim: SimConfig) -> None:
    needs = controller.needs_phantom()
    phantom_kind = sim.phantom.kind if sim.phantom else None
    if "phantom_wire" in needs and phantom_kind != "skull":
        raise reader.fail(
            "sim.phantom.kind", phantom_kind, "skull: a phantom_wire constraint follows its wire"
        )
    if "phantom_boundary" in needs and phantom_kind is None:
        raise reader.fail("sim.phantom", None, "a phantom: a phantom_boundary constraint needs its mesh")
    # Refused, not warned: a boundary guards only the length it samples, and which part of the
    # shaft is inside the anatomy changes as the tool moves along its axis; the whole shaft costs
    # little more (points far from the walls need no query), a warning can go unread.
    shaft = sim.tool.shaft_length
    for i, spec in enumerate(controller.constraints):
        if getattr(spec, "kind", None) == "phantom_boundary" and spec.params["shaft_length"] < shaft:
            raise reader.fail(
                f"controller.constraints[{i}].shaft_length",
                spec.params["shaft_length"],
                f"at least the tool's shaft, {shaft:g} m (sim.robot.tool.shaft_length): the boundary"
                " would leave the rest of the shaft unguarded inside the anatomy",
            )


def _hand(reader: Reader, operator: dict) -> tuple[int | None, HandParams]:
    """`operator.subject` (None without one) and the hand: the subject's drawn parameters
    (sims/subjects.py), the keys of `operator.hand` over them."""
    subject = operator.get("subject")
    if subject is not None:
        subject = reader.integer(subject, "operator.subject", minimum=0)
        if subject > MAX_SUBJECT:
            raise reader.fail("operator.subject", subject, f"an integer <= {MAX_SUBJECT}")
    drawn = subject_hand(subject) if subject is not None else None
    return subject, reader.params(HandParams, operator.get("hand"), "operator.hand", drawn)


def _check_wire(reader: Reader, script: Script, sim: SimConfig, mode: str) -> None:
    """A trace_path of the wire needs the skull phantom, in the world frame the tip moves in
    (cooperative, freehand; not a master's)."""
    for index in script.wire_steps:
        key = f"operator.script[{index}].trace_path"
        if sim.phantom is None or sim.phantom.kind != "skull":
            raise reader.fail(key, "wire", "a path of points: the wire is the skull phantom's (sim.phantom)")
        if mode == "teleop":
            raise reader.fail(key, "wire", "a path of points: the master's frame is not the phantom's")


def _check_speeds(reader: Reader, script: Script, hand: HandParams) -> None:
    """A scripted speed the hand cannot reach is a contradiction in the file, not a speed to cut
    down quietly to `operator.hand.max_velocity`."""
    for index, step in enumerate(script.steps):
        if step.speed is not None and step.speed > hand.max_velocity:
            raise reader.fail(
                f"operator.script[{index}].speed",
                step.speed,
                f"at most operator.hand.max_velocity, {hand.max_velocity:g} m/s (the hand's top speed)",
            )


def _rates(reader: Reader, head: dict, sim: SimConfig) -> tuple[Rates, int, int, int]:
    """The session's rates, and the ticks per master-loop and controller cycle, physics steps
    per tick."""
    substeps = _physics_substeps(reader, head, sim)
    master_every = _ticks_per_cycle(reader, head, "master_loop_rate_hz")
    control_every = _ticks_per_cycle(reader, head, "controller_rate_hz")
    tick_hz = 1.0 / TICK_S
    rates = Rates(tick_hz, tick_hz * substeps, tick_hz / master_every, tick_hz / control_every)
    return rates, master_every, control_every, substeps


def _trace_chunk(reader: Reader, head: dict) -> int:
    """`session.trace_chunk_s`: the simulated time between two writes of the trace, in whole
    ticks (a chunk is what a killed run can lose, and what the rings hold)."""
    seconds = reader.seconds(head.get("trace_chunk_s", TRACE_CHUNK_S), "session.trace_chunk_s", positive=True)
    ticks = seconds / TICK_S
    if seconds > MAX_TRACE_CHUNK_S or abs(ticks - round(ticks)) > 1e-9 * max(ticks, 1.0):
        raise reader.fail(
            "session.trace_chunk_s",
            seconds,
            f"a whole number of {TICK_S:g} s ticks, at most {MAX_TRACE_CHUNK_S:g} s"
            f" (default {TRACE_CHUNK_S:g})",
        )
    return round(ticks)


def _has_head(document: object) -> bool:
    return isinstance(document, dict) and isinstance(document.get("session"), dict)


def _parse_session(document: object, file: str) -> SessionConfig:
    """The session a parsed document describes; `file` names it in errors and is the folder
    its relative references are read from."""
    reader = Reader(file)
    mode = document.get("session", {}).get("mode", "cooperative") if _has_head(document) else "cooperative"
    sections = _sections(reader, document, mode)
    head, mode, duration, seed = _head(reader, sections)
    if mode == "freehand":  # before parse_sim: its robot keys would be read as a robot's
        _check_no_robot(reader, sections["sim"])
    sim = parse_sim(sections["sim"], file)
    rates, master_every, control_every, substeps = _rates(reader, head, sim)
    if sim.world.timestep != TICK_S / substeps:
        sim = dataclasses.replace(sim, world=dataclasses.replace(sim.world, timestep=TICK_S / substeps))
    scaling, controller = _robot_sections(reader, sections, mode, rates, sim)
    operator = reader.mapping(
        sections["operator"], "operator", ("script",), ("hand", "subject"), none_is_empty=True
    )
    subject, hand = _hand(reader, operator)
    script = read_script(reader, operator["script"])
    _check_wire(reader, script, sim, mode)
    _check_speeds(reader, script, hand)
    return SessionConfig(
        teleop=_teleop_sections(reader, document, rates) if mode == "teleop" else None,
        freehand=_freehand_section(reader, sections["freehand"], sim) if mode == "freehand" else None,
        name=_name(reader, head, file),
        mode=mode,
        duration=duration,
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
        subject=subject,
        faults=parse_faults(reader, document.get("faults"), mode, duration),
        rates=rates,
        trace_chunk_ticks=_trace_chunk(reader, head),
        task=parse_task(reader, document.get("task"), sim.tissues, len(script.segment_kinds)),
    )


def _robot_sections(
    reader: Reader, sections: dict, mode: str, rates: Rates, sim: SimConfig
) -> tuple[ScalingConfig | None, ControllerConfig | None]:
    """The scaling and the controller of a mode with a robot (none in freehand mode)."""
    if mode == "freehand":
        return None, None
    # The filters' design noise unless the file gives one; a noiseless sensor keeps their own.
    noisiest = sim.tip_sensor.worst_reading_sigma or None
    scaling = parse_scaling(sections["scaling"], reader.file, rates=rates, measurement_noise=noisiest)
    if scaling.mode != mode:
        raise reader.fail("scaling.mode", scaling.mode, f"the session's mode, {mode}")
    controller = parse_controller(sections["controller"], reader.file)
    _check_phantom_needs(reader, controller, sim)
    return scaling, controller


def _check_no_robot(reader: Reader, sim: dict) -> None:
    """Freehand: `sim.robot` may give the instrument (`tool`) only, and nothing registers the
    phantom for a controller (`sim.registration`)."""
    robot = sim.get("robot")
    if isinstance(robot, dict):
        for key in _NO_ROBOT:
            if key in robot:
                raise reader.fail(
                    f"sim.robot.{key}", robot[key], "no robot key: the hand holds the tool (freehand)"
                )
    if sim.get("registration") is not None:
        raise reader.fail(
            "sim.registration",
            sim["registration"],
            "null or absent: no controller knows the phantom (freehand)",
        )


def _freehand_section(reader: Reader, section: dict, sim: SimConfig) -> FreehandSections:
    """`freehand: {grip: {...}, wire_offset: m}`; the offset only over a skull (its wire)."""
    table = reader.mapping(section, "freehand", (), ("grip", "wire_offset"), none_is_empty=True)
    skull = sim.phantom is not None and sim.phantom.kind == "skull"
    offset = table.get("wire_offset", WIRE_OFFSET if skull else None)
    if offset is not None:
        offset = reader.number(offset, "freehand.wire_offset", minimum=0.0, maximum=MAX_WIRE_OFFSET, unit="m")
        if not skull:
            raise reader.fail("freehand.wire_offset", offset, "null or absent: no skull phantom, no wire")
    return FreehandSections(reader.params(GripParams, table.get("grip"), "freehand.grip"), offset)


def _rate_schema(note: str) -> js.Schema:
    return {**js.number(positive=True, unit="Hz", note=note), "type": ["number", "null"]}


def _head_schema() -> js.Schema:
    """`session:`, as `_head`, `_name` and `_rates` read it."""
    divisor = "1000 Hz (the tick rate) divided by a whole number: 1000, 500...; null: the tick rate."
    name = js.string("Names the trace file (out/<name>.rrd); default: the file's stem.")
    return js.mapping(
        {
            "name": {**name, "pattern": f"^{_NAME.pattern}$"},
            "mode": js.enum(MODES, "Default: cooperative."),
            "duration": {**js.seconds(positive=True, note="Default 10."), "maximum": MAX_DURATION_S},
            "seed": js.integer(minimum=0),
            "physics_rate_hz": _rate_schema("A whole multiple of 1000 Hz; null: 1 / sim.world.timestep."),
            "master_loop_rate_hz": _rate_schema(divisor),
            "controller_rate_hz": _rate_schema(divisor),
            "trace_chunk_s": {
                **js.seconds(positive=True, note=f"Whole ticks; default {TRACE_CHUNK_S:g}."),
                "maximum": MAX_TRACE_CHUNK_S,
            },
        },
        null=True,
    )


def _teleop_schemas() -> dict[str, js.Schema]:
    """The sections of teleoperation: `master`, `mapping`, `fixtures`."""
    master = {
        "device": js.enum(tuple(DEVICE_SPECS), "Default: Touch."),
        "dynamics": js.params(MasterDynamics),
        "safety": js.params(SafetyParams),
        "passivity": js.params(PassivityParams),
    }
    fixtures = {
        "file": js.path("A fixture file (its own schema: fixtures.schema.json)."),
        "kept_updated": js.strings("Fixtures of the file an updater keeps armed."),
        "updater_stall": js.nullable(js.interval("The window in which that updater stalls.")),
    }
    return {
        "master": js.mapping(master, null=True),
        "mapping": js.params(MappingParams),
        "fixtures": js.mapping(fixtures, ("file",), null=True),
    }


def _freehand_schema() -> js.Schema:
    """`freehand:`, as `_freehand_section` reads it (the offset's need of a skull: the loader's)."""
    offset = js.number(minimum=0.0, maximum=MAX_WIRE_OFFSET, unit="m", note="Default 0.003 over a skull.")
    return js.mapping(
        {"grip": js.params(GripParams), "wire_offset": {**offset, "type": ["number", "null"]}}, null=True
    )


def _mode_rules() -> js.Schema:
    """What the session's mode decides: the sections it refuses (`_MODE_SECTIONS`, even null),
    the scaling's mode (the session's), the fault kinds the mode has, and in freehand mode the
    robot's keys of `sim` (`_check_no_robot`)."""

    def mode_is(mode: str) -> js.Schema:
        return {"properties": {"mode": {"const": mode}}}

    def refused(mode: str) -> dict[str, js.Schema]:
        return {key: {"not": {}, "description": why} for key, why in _MODE_SECTIONS[mode].items()}

    def faults_of(mode: str) -> js.Schema:
        return {"items": {"properties": {"kind": {"enum": list(fault_schedule.MODE_KINDS[mode])}}}}

    def session_is(*modes: str) -> js.Schema:
        session = {"type": "object", "properties": {"mode": {"enum": list(modes)}}, "required": ["mode"]}
        return {"properties": {"session": session}, "required": ["session"]}

    no_robot = {
        "properties": {
            "robot": {"properties": {key: {"not": {}} for key in _NO_ROBOT}},
            "registration": {"type": "null"},
        }
    }
    teleop = {"type": "object", **mode_is("teleop"), "required": ["mode"]}
    return {
        "allOf": [
            {
                "if": session_is("teleop"),
                "then": {
                    "properties": {"scaling": teleop, "faults": faults_of("teleop"), **refused("teleop")},
                    "required": ["scaling"],
                },
            },
            {
                "if": session_is("freehand"),
                "then": {
                    "properties": {"sim": no_robot, "faults": faults_of("freehand"), **refused("freehand")}
                },
            },
            {
                "if": {"not": session_is("teleop", "freehand")},
                "then": {
                    "properties": {
                        **refused("cooperative"),
                        "scaling": mode_is("cooperative"),
                        "faults": faults_of("cooperative"),
                    }
                },
            },
        ]
    }


def schema() -> js.Schema:
    """The JSON Schema of a session file. Not described (the loader's alone): a fault window
    starting after the session's end, constraints needing a phantom the sim lacks, rates that
    are not whole multiples or divisors of the tick, the fixture file's contents, and what the
    admission (`teleop.admission`) refuses as beyond what a run can honour."""
    sections = {
        "session": _head_schema(),
        "sim": sim_schema(),
        "scaling": scaling_schema(),
        "controller": controller_config.schema(),
        "operator": js.mapping(
            {
                "script": script_schema(),
                "hand": js.params(HandParams),
                "subject": {
                    **js.integer(
                        minimum=0,
                        note="An individual operator: its hand drawn from documented distributions"
                        " (docs/operator.md); operator.hand keys override.",
                    ),
                    "maximum": MAX_SUBJECT,
                },
            },
            ("script",),
        ),
        **_teleop_schemas(),
        "freehand": _freehand_schema(),
        "faults": fault_schedule.schema(),
        "task": task_config.schema(),
    }
    body = js.mapping({name: sections[name] for name in _SECTIONS}, ("operator",))
    return {**body, **_mode_rules()}


__all__ = [
    "TICK_S",
    "FreehandSections",
    "SessionConfig",
    "SessionConfigError",
    "SessionErrors",
    "TeleopSections",
    "load_session",
    "load_session_document",
]
