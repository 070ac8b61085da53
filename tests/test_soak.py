"""The soak (benchmarks/soak.py) as a CI test: 20 randomized short sessions over 2 workers, with
injected faults, break no safety invariant, raise nothing, and leave traces rerun's own reader
reads and that agree with their summaries; and the soak's checks do catch a disagreement."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from conftest import session_variant

from teleop.session import load_session, run_session

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))
import soak  # noqa: E402  (a script of benchmarks/, not a package)


def test_a_20_session_soak_breaks_nothing() -> None:
    command = [sys.executable, str(BENCHMARKS / "soak.py"), "--sessions", "20", "--seed", "0"]
    environment = {**os.environ, "PYTHONPATH": str(BENCHMARKS.parent)}  # this tree's code, not an install's
    done = subprocess.run(
        [*command, "--workers", "2", "--duration", "1"],
        capture_output=True,
        text=True,
        check=False,
        env=environment,
    )
    assert done.returncode == 0, done.stderr
    line = json.loads(done.stdout.strip().splitlines()[-1])
    assert line["sessions"] == 20
    assert line["faults_injected"] > 0  # the schedule did inject faults
    assert line["invariant_violations"] == 0, done.stderr
    assert line["uncaught_exceptions"] == 0, done.stderr
    assert line["unreadable_traces"] == 0, done.stderr
    assert line["peak_rss_mb"] <= line["rss_bound_mb"]


def test_the_soak_catches_a_summary_that_disagrees_with_its_trace(tmp_path: Path) -> None:
    bias = [{"kind": "tip_sensor_bias", "start": 0.1, "end": 0.2, "bias": [0.0, 0.0, 0.001]}]
    path = session_variant(tmp_path, "membrane_peel", {"faults": bias})
    summary = run_session(load_session(path), tmp_path / "run.rrd", duration=0.3)
    assert soak.agreement(summary) == []
    assert summary["faults"]["tip_sensor_bias"] == 1
    wrong = {**summary, "faults": {**summary["faults"], "tip_sensor_bias": 2}}
    assert soak.agreement(wrong) == ["trace has 1 tip_sensor_bias onsets, the summary 2"]
    wrong = {**summary, "peak_tip_force_n": summary["peak_tip_force_n"] * 1.001 + 1e-9}
    assert [text.split(" ")[1] for text in soak.agreement(wrong)] == ["peak"]
    wrong = {**summary, "tears": (summary["tears"] or 0) + 1}
    assert "tear events" in soak.agreement(wrong)[0]


def test_the_draws_cover_every_fault_the_issue_lists() -> None:
    # Dropouts, spikes, saturation (a small range), bias steps, an updater stall, a stall long
    # enough for the watchdog, contradictory constraints, and each scheduled kind the soak
    # expects an episode of.
    seen: set[str] = set()
    for index in range(200):
        _, changes = soak.draw(np.random.default_rng([0, index]), 2.0)
        sensor = changes.get("sim.tip_sensor", {})
        seen |= {fault["kind"] for fault in changes.get("faults", [])}
        seen |= {"dropout"} if sensor.get("dropout_probability") else set()
        seen |= {"spikes"} if sensor.get("spike_probability") else set()
        seen |= {"saturation"} if sensor.get("range", 0.05) < 0.05 else set()
        seen |= {"updater_stall"} if "fixtures.updater_stall" in changes else set()
        watchdog = [
            f
            for f in changes.get("faults", [])
            if f["kind"] == "slave_stall" and f["end"] - f["start"] > 0.12
        ]
        seen |= {"watchdog_timeout"} if watchdog else set()
        constraints = changes.get("controller.constraints", [])
        seen |= {"contradiction"} if any(c["name"].startswith("side_") for c in constraints) else set()
    expected = {"dropout", "spikes", "saturation", "updater_stall", "watchdog_timeout", "contradiction"}
    assert seen == expected | set(soak.EXPECTED)


def test_a_fault_inside_a_stall_is_not_expected_to_be_detected() -> None:
    # Found by the soak: a dead handle sensor all but 2 ms inside a slave stall (no samples).
    stall = {"kind": "slave_stall", "start": 0.495, "end": 0.714}
    dead = {"kind": "handle_sensor_dead", "start": 0.561, "end": 0.716}
    assert soak.free(dead, [stall, dead]) == 0.002
    assert soak.free(stall, [stall, dead]) == 0.219  # a stall is never masked by what it stops
    bias = {"kind": "tip_sensor_bias", "start": 0.5, "end": 0.6, "bias": [0, 0, 0.001]}
    assert soak.free(bias, [stall, bias]) == 0.1  # a bias is reported as injected, stall or not
    intent = {"kind": "non_finite_intent", "start": 0.70, "end": 0.75}
    assert soak.free(intent, [stall, intent]) == 0.016  # masked up to 20 ms after the stall
