"""Determinism across processes: the same session and seed, run by `teleop run` in two separate
interpreters with different hash seeds (set iteration order, dict-of-set walks), write the same
bits on every channel and the same events. `controller/solve_us` is the solver's wall time and
is left out."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from teleop.trace import read_events, read_trace

ROOT = Path(__file__).resolve().parents[1]
WALL_TIME = {"controller/solve_us"}


def _start(trace: Path, hash_seed: str) -> subprocess.Popen:
    environment = {**os.environ, "PYTHONHASHSEED": hash_seed}
    command = [sys.executable, "-m", "teleop.cli", "run", "membrane_peel", "--duration", "1", "--seed", "7"]
    return subprocess.Popen(
        [*command, "--trace", str(trace), "--json"],
        cwd=ROOT,
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_two_processes_write_bit_identical_traces(tmp_path: Path) -> None:
    first, second = tmp_path / "first.rrd", tmp_path / "second.rrd"
    runs = [_start(first, "1"), _start(second, "2")]  # two interpreters at once
    for run in runs:
        _, stderr = run.communicate(timeout=300)
        assert run.returncode == 0, stderr
    a, b = read_trace(first), read_trace(second)
    assert sorted(a) == sorted(b)
    assert len(a) > 10  # the run's channels, not an empty trace
    for name in sorted(set(a) - WALL_TIME):
        ticks_a, values_a = a[name]
        ticks_b, values_b = b[name]
        np.testing.assert_array_equal(ticks_a, ticks_b, err_msg=name)
        # Bit for bit: the float64 bytes, NaNs included (array_equal would call NaN != NaN).
        assert values_a.astype(np.float64).tobytes() == values_b.astype(np.float64).tobytes(), name
    assert len(a["tissue/force"][0]) == 1000  # 1 s at 1 kHz
    assert read_events(first) == read_events(second)
