"""The `teleop` command line: run sessions and studies, report traces, validate configs, inspect fixtures."""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import compliance
from compliance.config import read_yaml
from compliance.errors import ConfigError
from teleop import shipped
from teleop.session import SessionConfigError, SessionErrors, load_session, run_session
from teleop.session.interrupt import Interrupt, SessionInterruptedError
from teleop.trace import TraceWriteError

EXIT_OK = 0
EXIT_INVALID = 1  # a bad file or argument, a refused configuration, a failed run
EXIT_USAGE = 2
EXIT_SAFETY = 3  # the run finished with a safety violation (docs/safety.md)
EXIT_INTERRUPTED = 130  # the shell's code for SIGINT; SIGTERM and SIGHUP: 128 + their number


def _check_file(path: Path) -> list[Exception]:
    try:
        document = read_yaml(path)
    except ConfigError as exc:
        return [exc]
    # A session file may reference fixtures (its own `fixtures:` section): sessions first.
    if isinstance(document, dict) and "session" in document:
        try:
            load_session(path)
        except (*SessionErrors, SessionConfigError, ConfigError) as exc:
            return [exc]
        return []
    if isinstance(document, dict) and "study" in document:  # a study: its every condition's session
        from teleop.study.config import load_study

        try:
            load_study(path)
        except ConfigError as exc:
            return [exc]
        return []
    if isinstance(document, dict) and "fixtures" in document:
        return compliance.config.parse(path, document)[1]
    keys = sorted(document) if isinstance(document, dict) else document
    return [
        ConfigError(
            str(path),
            "<top level>",
            keys,
            "a fixture config ('fixtures'), a session ('session') or a study ('study')",
        )
    ]


def command_check(arguments: argparse.Namespace) -> int:
    status = EXIT_OK
    for name in arguments.files:
        try:
            errors = _check_file(shipped.resolve(name))
        except shipped.UnknownConfigError as exc:
            errors = [exc]
        if errors:
            status = EXIT_INVALID
            for error in errors:
                print(f"ERROR {error}")
        else:
            print(f"OK {name}")
    return status


def command_grid(arguments: argparse.Namespace) -> int:
    """Print the fixture set's wrench along a line of positions: a quick look at a config."""
    if arguments.steps < 1:
        print(f"ERROR --steps: got {arguments.steps}, expected a number of positions >= 1", file=sys.stderr)
        return EXIT_USAGE
    try:
        fixtures = compliance.load(arguments.file)
    except ConfigError as exc:
        print(f"ERROR {exc}", file=sys.stderr)
        return EXIT_INVALID
    axis = "xyz".index(arguments.axis)
    offsets = np.linspace(arguments.start, arguments.stop, arguments.steps)
    positions = np.tile(np.asarray(arguments.origin, dtype=float), (len(offsets), 1))
    positions[:, axis] += offsets
    rotations = np.broadcast_to(np.eye(3), (len(offsets), 3, 3)).copy()
    zeros = np.zeros_like(positions)
    print(f"{arguments.file}: fixtures {', '.join(fixtures.names)}; wrench along {arguments.axis} at rest")
    header = ("x [mm]", "y [mm]", "z [mm]", "fx [N]", "fy [N]", "fz [N]")
    print(" ".join(f"{title:>9}" for title in header), f"{'|tau| [N m]':>12}")
    # The field itself: timeouts are neither consulted nor counted.
    wrenches = fixtures.evaluate_many(positions, rotations, zeros, zeros, count_timeout=False)
    for position, wrench in zip(positions, wrenches, strict=True):
        x, y, z = position * 1e3
        fx, fy, fz = wrench[:3]
        print(f"{x:9.3f} {y:9.3f} {z:9.3f} {fx:9.4f} {fy:9.4f} {fz:9.4f} {np.linalg.norm(wrench[3:]):12.5f}")
    return EXIT_OK


def _progress(tick: int, ticks: int) -> None:
    width = 30
    done = int(width * tick / max(ticks, 1))
    print(
        f"\r[{'#' * done}{'.' * (width - done)}] {tick / max(ticks, 1):4.0%}",
        end="",
        file=sys.stderr,
        flush=True,
    )


def _cell(key: str, value: object) -> str:
    if key == "faults" and isinstance(value, dict):  # the kinds that occurred, of all watched
        seen = [f"{kind} {count}" for kind, count in value.items() if count]
        return ", ".join(seen) if seen else f"none (of {len(value)} kinds watched)"
    if key == "safety_violations" and isinstance(value, list):
        return "; ".join(value) if value else "none"
    return str(value)


def _table(summary: dict) -> str:
    width = max(len(key) for key in summary)
    return "\n".join(f"{key:<{width}}  {_cell(key, value)}" for key, value in summary.items())


def _run_options(arguments: argparse.Namespace, config):
    """The session with `run`'s options applied (--gui), or None after printing why an option
    is refused (a usage error)."""
    if arguments.gui:
        from dataclasses import replace

        if sys.platform.startswith("linux") and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        ):
            # PyBullet's GUI would end the process from C ("cannot connect to X server").
            print("ERROR --gui: no display (DISPLAY is not set); run without --gui", file=sys.stderr)
            return None
        config = replace(config, sim=replace(config.sim, world=replace(config.sim.world, gui=True)))
    if arguments.duration is not None and not 0 < arguments.duration < float("inf"):
        print(f"ERROR --duration: got {arguments.duration}, expected finite seconds > 0", file=sys.stderr)
        return None
    if arguments.seed is not None and arguments.seed < 0:
        print(f"ERROR --seed: got {arguments.seed}, expected an integer >= 0", file=sys.stderr)
        return None
    return config


def command_run(arguments: argparse.Namespace) -> int:
    try:
        config = load_session(shipped.resolve(arguments.session))
    except (*SessionErrors, SessionConfigError, ConfigError, shipped.UnknownConfigError) as exc:
        print(f"ERROR {exc}", file=sys.stderr)
        return EXIT_INVALID
    config = _run_options(arguments, config)
    if config is None:
        return EXIT_USAGE
    trace = Path(arguments.trace) if arguments.trace else Path("out") / f"{config.name}.rrd"
    try:
        with Interrupt() as interrupt:  # SIGTERM, SIGHUP, SIGINT: the run stops at the end of a tick
            summary = run_session(
                config,
                trace,
                seed=arguments.seed,
                duration=arguments.duration,
                realtime=arguments.realtime,
                progress=None if arguments.json else _progress,
                interrupt=interrupt,
            )
    except TraceWriteError as exc:
        print(f"ERROR {exc.path}: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except SessionInterruptedError as exc:
        print(f"\n{exc}: the trace of the ticks run is in {trace}", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:  # before the handlers are in place
        print(f"\ninterrupted: the trace of the ticks run is in {trace}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except ConfigError as exc:  # refused while building (needs the physics: a phantom crossing the tool)
        print(f"ERROR {exc}; refused before the run (the trace holds the event: {trace})", file=sys.stderr)
        return EXIT_INVALID
    except Exception as exc:  # a failure inside the simulation: say what, and where the trace is
        print(
            f"\nERROR {arguments.session}: the session failed ({type(exc).__name__}: {exc});"
            f" the trace up to the failure is in {trace}",
            file=sys.stderr,
        )
        return EXIT_INVALID
    if arguments.json:
        print(json.dumps(summary))
    else:
        print(file=sys.stderr)
        print(_table(summary))
    if summary["safety_violations"]:
        for violation in summary["safety_violations"]:
            print(f"SAFETY VIOLATION {arguments.session}: {violation}", file=sys.stderr)
        return EXIT_SAFETY
    return EXIT_OK


def command_report(arguments: argparse.Namespace) -> int:
    trace = Path(arguments.trace)
    if not trace.is_file():
        print(f"ERROR {trace}: no such trace file", file=sys.stderr)
        return EXIT_INVALID
    from teleop import report  # matplotlib: only this command draws

    try:
        loaded = report.load(trace)
    except (OSError, ValueError) as exc:
        print(f"ERROR {trace}: not a readable vfteleop trace ({exc})", file=sys.stderr)
        return EXIT_INVALID
    if loaded.cut:
        print(
            f"WARNING {trace}: the trace was cut short (its run was killed, or the file truncated);"
            f" the report is of the {loaded.ticks} ticks of its complete chunks",
            file=sys.stderr,
        )
    summary = report.summary_of(loaded)
    try:
        files = report.plot(loaded, Path(arguments.out) if arguments.out else trace.with_suffix(""))
    except OSError as exc:
        print(
            f"ERROR {exc.filename or arguments.out}: cannot write the plots ({exc.strerror})", file=sys.stderr
        )
        return EXIT_INVALID
    summary["plots"] = [str(f) for f in files]
    print(json.dumps(summary) if arguments.json else _table(summary))
    return EXIT_OK


def command_list(arguments: argparse.Namespace) -> int:
    """The shipped configs by the name `run` and `check` accept, their kind and the first sentence
    of their heading comment."""
    for name, path in shipped.shipped().items():
        print(f"{name:24} {shipped.KINDS[path.parent.name]:8} {_first_sentence(path)}")
    return EXIT_OK


def _first_sentence(path: Path) -> str:
    """The first sentence of the file's leading comment block (it may span lines), past the
    editor's `# yaml-language-server: $schema=...` line."""
    lines = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        if not line.startswith("# yaml-language-server:"):
            lines.append(line.lstrip("#").strip())
    text = " ".join(lines)
    end = text.find(". ")
    return text if end < 0 else text[: end + 1]


def command_schema(arguments: argparse.Namespace) -> int:
    """Print the JSON Schema of a config file kind (configs/schemas/ holds them)."""
    from teleop import schema  # only this command needs the schemas built

    sys.stdout.write(schema.text(arguments.kind))
    return EXIT_OK


def _study_arguments(arguments: argparse.Namespace) -> tuple[tuple[int, ...] | None, int] | str:
    """The parsed `--seeds` and `--workers`, or the usage error's message."""
    from teleop.study.runner import parse_seeds

    workers = os.cpu_count() or 1 if arguments.workers is None else arguments.workers
    if workers < 1:
        return f"--workers: got {workers}, expected an integer >= 1"
    if arguments.trace_every is not None and arguments.trace_every < 1:
        return f"--trace-every: got {arguments.trace_every}, expected an integer >= 1"
    if arguments.ray_address is not None and arguments.executor != "ray":
        return "--ray-address: only with --executor ray"
    try:
        seeds = None if arguments.seeds is None else parse_seeds(arguments.seeds)
    except ValueError as exc:
        return str(exc)
    return seeds, workers


def command_study(arguments: argparse.Namespace) -> int:
    """Run a study's missing trials, then summarize, compare and report them (docs/studies.md)."""
    from teleop.study.config import load_study
    from teleop.study.executor import ExecutorError
    from teleop.study.results import ForeignResultsError, ResultsFolderError
    from teleop.study.runner import ExecutorFailedError, run_study

    parsed = _study_arguments(arguments)
    if isinstance(parsed, str):
        print(f"ERROR {parsed}", file=sys.stderr)
        return EXIT_USAGE
    seeds, workers = parsed
    try:
        study = load_study(shipped.resolve(arguments.study))
    except (ConfigError, SessionConfigError, shipped.UnknownConfigError) as exc:
        print(f"ERROR {exc}", file=sys.stderr)
        return EXIT_INVALID
    out = Path(arguments.out) if arguments.out else Path("out") / "studies" / study.name
    try:
        result = run_study(
            study, out, workers=workers, executor=arguments.executor, ray_address=arguments.ray_address,
            seeds=seeds, trace_every=arguments.trace_every, force=arguments.force, progress=True,
            log=lambda line: print(line, file=sys.stderr),
        )  # fmt: skip
    except (ExecutorError, ForeignResultsError, ResultsFolderError) as exc:
        print(f"ERROR {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ExecutorFailedError as exc:
        print(f"\nERROR {arguments.study}: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except KeyboardInterrupt:
        print(f"\ninterrupted: the finished trials are in {out}; run again to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    _print_study(arguments, result)
    return EXIT_INVALID if result.failed else EXIT_OK


def _print_study(arguments: argparse.Namespace, result) -> None:
    """The main table (or, `--json`, one JSON summary of the run) and the failed trials."""
    failed = [row for row in result.rows if row["status"] != "ok"]
    if result.extra.get("removed"):
        print(f"--force: removed {len(result.extra['removed'])} rows of another study", file=sys.stderr)
    if arguments.json:
        paths = {k: [str(p) for p in v] if isinstance(v, list) else str(v) for k, v in result.paths.items()}
        summary = {"rows": len(result.rows), "failed": len(failed), "ran": result.ran}
        print(json.dumps({**summary, "skipped": result.skipped, "paths": paths}))
    else:
        print(result.table)
    for row in failed:
        print(
            f"FAILED {row['condition']} subject {row['subject']} seed {row['seed']}: {row['message']}",
            file=sys.stderr,
        )
    if not arguments.json:
        print(
            f"{len(result.rows)} trials ({result.ran} run now, {len(failed)} failed)"
            f" in {result.paths['out']}",
            file=sys.stderr,
        )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="teleop", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    check = commands.add_parser("check", help="validate config files")
    check.add_argument("files", nargs="+", metavar="FILE", help="config files, or names `teleop list` prints")
    check.set_defaults(run=command_check)
    grid = commands.add_parser("grid", help="tabulate a fixture file's wrench along a line")
    grid.add_argument("file", metavar="FILE")
    grid.add_argument("--axis", choices=("x", "y", "z"), default="z")
    grid.add_argument("--origin", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "Z"))
    grid.add_argument("--start", type=float, default=-0.005, help="m")
    grid.add_argument("--stop", type=float, default=0.005, help="m")
    grid.add_argument("--steps", type=int, default=11)
    grid.set_defaults(run=command_grid)
    run = commands.add_parser("run", help="run a session and write its trace")
    run.add_argument("session", metavar="SESSION", help="a session file, or a name `teleop list` prints")
    run.add_argument("--trace", help="trace path (default out/<session>.rrd)")
    run.add_argument("--seed", type=int)
    run.add_argument("--duration", type=float, help="simulated seconds")
    run.add_argument("--gui", action="store_true")
    run.add_argument("--realtime", action="store_true")
    run.add_argument("--json", action="store_true", help="print one JSON summary")
    run.set_defaults(run=command_run)
    report = commands.add_parser("report", help="plot and summarize a trace")
    report.add_argument("trace", metavar="TRACE.rrd")
    report.add_argument("--out", help="stem of the PNG files (default: next to the trace)")
    report.add_argument("--json", action="store_true")
    report.set_defaults(run=command_report)
    study = commands.add_parser("study", help="run a study: conditions x subjects x seeds, resumable")
    study.add_argument("study", metavar="STUDY.yaml", help="a study file (docs/studies.md)")
    study.add_argument("--out", help="results folder (default out/studies/<name>)")
    study.add_argument("--workers", type=int, help="processes, or a local Ray's CPUs (default: the cores)")
    study.add_argument("--executor", choices=("local", "ray"), default="local")
    study.add_argument("--ray-address", help="a Ray cluster (host:port, ray://host:port, auto)")
    study.add_argument("--seeds", help="the seeds to run instead of the study's, e.g. 1-5,9")
    study.add_argument("--trace-every", type=int, metavar="K", help="keep every K-th trial's trace")
    study.add_argument("--force", action="store_true", help="delete another study's rows in --out")
    study.add_argument("--json", action="store_true", help="print one JSON summary of the run")
    study.set_defaults(run=command_study)
    listing = commands.add_parser("list", help="list the shipped configs")
    listing.set_defaults(run=command_list)
    schemas = commands.add_parser("schema", help="print the JSON Schema of a config file kind")
    schemas.add_argument("kind", choices=("session", "fixtures"))
    schemas.set_defaults(run=command_schema)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    arguments = build_parser().parse_args(argv)
    try:
        return arguments.run(arguments)
    except BrokenPipeError:
        # The reader went away (`teleop list | head`): not an error of ours. Point stdout at
        # devnull so that the interpreter's final flush does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
