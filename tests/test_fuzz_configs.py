"""Fuzzed configs (issue 13): every shipped session and fixture file, mutated on its parsed tree
and on its raw text (fuzz_mutations.py), must end in a ConfigError naming the file, or load.
`teleop check` exits 0 or 1 with short OK/ERROR lines and `teleop run --duration 0.01` exits 0,
1 (one ERROR line) or 3 (a safety violation): never a traceback, never another exception, never
a hang (a per-example alarm fails the example).

Examples per test: VFTELEOP_FUZZ_EXAMPLES (default 100) for load and check, and
VFTELEOP_FUZZ_RUN_EXAMPLES (default 10) for run, which builds a world each time; for a longer
hunt: `VFTELEOP_FUZZ_EXAMPLES=5000 python -m pytest tests/test_fuzz_configs.py`."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from fuzz_mutations import (
    CONFIGS,
    FIXTURE_FILES,
    SESSION_FILES,
    number_mutations,
    text_mutations,
    tree_mutations,
)
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import compliance
from core.config import ConfigError
from teleop.cli import EXIT_INVALID, EXIT_OK, EXIT_SAFETY, main
from teleop.session import load_session

EXAMPLES = int(os.environ.get("VFTELEOP_FUZZ_EXAMPLES", "100"))
RUN_EXAMPLES = int(os.environ.get("VFTELEOP_FUZZ_RUN_EXAMPLES", "10"))
HANG_S = 20.0  # s: a load or check takes ~30 ms; this bounds a hang, it does not time the reader
RUN_HANG_S = 120.0  # s: a 10 ms run builds a world (~1 s), a subprocess's imports included
MESSAGE_CHARS = 2000  # a message shows cut values, never a whole file or an expanded alias

FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.large_base_example],
)
FILES = [*SESSION_FILES, *FIXTURE_FILES]
# The sinus builds a 327,680-triangle cavity (~10 s): loaded and checked, not run.
RUN_FILES = [path for path in SESSION_FILES if path.stem != "sinus_forbidden_region"]


class HangError(Exception):
    """An example ran past its alarm."""


@contextlib.contextmanager
def alarm(seconds: float):
    def ring(signum, frame):
        raise HangError(f"no answer within {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of configs/: a mutated file is written beside its original's copy, so that the
    relative paths it holds (../fixtures/..., meshes/...) still lead to the shipped files."""
    root = tmp_path_factory.mktemp("fuzz") / "configs"
    shutil.copytree(CONFIGS, root)
    return root


def write(workspace: Path, source: Path, data: str | bytes) -> Path:
    path = workspace / source.parent.name / f"fuzzed_{source.name}"
    path.write_bytes(data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data)
    return path


def assert_names_file(error: ConfigError, path: Path) -> None:
    assert error.file == str(path), error
    assert error.key, error
    assert str(error).startswith(f"{path}: "), error
    assert len(str(error)) < MESSAGE_CHARS, str(error)[:MESSAGE_CHARS]


def load_or_refuse(path: Path, source: Path) -> None:
    """`load` of the file's kind: a ConfigError naming the file, or a config."""
    with alarm(HANG_S):
        try:
            load_session(path) if source in SESSION_FILES else compliance.load(path)
        except ConfigError as error:
            assert_names_file(error, path)
            event("refused")
        else:
            event("loaded")


def check(path: Path) -> None:
    """`teleop check FILE`: 0 with `OK`, or 1 with ERROR lines naming the file; no other exception."""
    out = io.StringIO()
    with alarm(HANG_S), contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        status = main(["check", str(path)])
    lines = out.getvalue().splitlines()
    assert "Traceback" not in out.getvalue()
    if status == EXIT_OK:
        assert lines == [f"OK {path}"]
    else:
        assert status == EXIT_INVALID, out.getvalue()
        assert lines and all(line.startswith(f"ERROR {path}: ") for line in lines), out.getvalue()
        assert all(len(line) < MESSAGE_CHARS for line in lines)


def mutations(source: Path) -> st.SearchStrategy:
    return st.tuples(
        st.just(source), tree_mutations(source) | text_mutations(source) | number_mutations(source)
    )


mutated = st.sampled_from(FILES).flatmap(mutations)


@FUZZ
@given(case=mutated)
def test_load_ends_in_a_config_error_naming_the_file_or_loads(workspace: Path, case) -> None:
    source, data = case
    load_or_refuse(write(workspace, source, data), source)


@FUZZ
@given(case=mutated)
def test_check_exits_0_or_1_with_short_lines(workspace: Path, case) -> None:
    source, data = case
    check(write(workspace, source, data))


# Half of the runs get numbers of the right type (scaled), so that they load and reach the simulation.
run_mutated = st.sampled_from(RUN_FILES).flatmap(
    lambda source: st.tuples(st.just(source), number_mutations(source)) | mutations(source)
)


@settings(FUZZ, max_examples=RUN_EXAMPLES)
@given(case=run_mutated)
def test_run_exits_with_a_code_and_one_error_line(workspace: Path, case) -> None:
    source, data = case
    path = write(workspace, source, data)
    trace = workspace / "fuzzed.rrd"
    command = [sys.executable, "-m", "teleop.cli", "run", str(path), "--duration", "0.01"]
    done = subprocess.run(
        [*command, "--trace", str(trace), "--json"],
        capture_output=True,
        text=True,
        timeout=RUN_HANG_S,
        cwd=Path(__file__).resolve().parents[1],
    )
    assert "Traceback" not in done.stderr, done.stderr
    event(f"exit {done.returncode}")
    assert done.returncode in (EXIT_OK, EXIT_INVALID, EXIT_SAFETY), done.stderr
    if done.returncode == EXIT_INVALID:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("ERROR "), done.stderr
        # A config the reader accepted must not fail inside the simulation.
        assert "the session failed" not in lines[0], lines[0]
        assert len(lines[0]) < MESSAGE_CHARS
