"""The suturing session (configs/sessions/suturing_fixtures.yaml): the task's phase in the trace every
tick and each change an event; the needle pad's and the task's configuration errors."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from core.config import ConfigError
from teleop.session.config import load_session, load_session_document
from teleop.session.runner import run_session
from teleop.trace import read_events, read_trace

SESSIONS = Path(__file__).resolve().parents[1] / "configs" / "sessions"
FIXTURES, MANUAL = SESSIONS / "suturing_fixtures.yaml", SESSIONS / "suturing_manual.yaml"


def test_phase_channel_and_events(tmp_path) -> None:
    """1.5 s: the approach ends (the point reaches the entry) and the yaw begins; the channel
    reads 0 before the event's tick and 1 from it on."""
    trace = tmp_path / "suturing_fixtures.rrd"
    summary = run_session(load_session(FIXTURES), trace, duration=1.5)
    assert summary["controller_failures"] == 0
    events = [(tick, text) for tick, text in read_events(trace) if text.startswith("task:")]
    assert events[0] == (0, "task: approach")
    tick, text = events[1]
    assert text.startswith("task: approach -> yaw (point within 0.05 mm of")
    ticks, phase = read_trace(trace)["task/phase"]
    phase = np.asarray(phase)[:, 0]
    assert set(phase[np.asarray(ticks) < tick]) == {0.0} and set(phase[np.asarray(ticks) >= tick]) == {1.0}
    ticks, pad = read_trace(trace)["tissue/needle_pad"]
    assert np.asarray(pad).shape[1] == 5  # depth, force, the needle point's x, y, z


def _document(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


def _refused(document: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        load_session_document(document, str(FIXTURES))


def test_pad_refuses_points_off_its_surface_or_out_of_reach() -> None:
    document = _document(FIXTURES)
    off = copy.deepcopy(document)
    off["sim"]["tissue"]["entry"][2] += 1e-4
    _refused(off, r"sim.tissue.entry.*a point on the pad's surface")
    far = copy.deepcopy(document)
    far["sim"]["tissue"]["exit"][0] = far["sim"]["tissue"]["entry"][0] + 0.02
    _refused(far, r"sim.tissue.exit.*the needle's reach")


def test_task_needs_a_pad_and_a_button_in_the_script() -> None:
    document = _document(FIXTURES)
    late = copy.deepcopy(document)
    late["task"]["button_segment"] = 99
    _refused(late, r"task.button_segment.*a segment of the script")
    no_pad = copy.deepcopy(document)
    no_pad["sim"]["tissue"] = {"kind": "slab", "point": [0.6, 0.0, 0.28], "normal": [0, 0, 1]}
    _refused(no_pad, r"task.kind.*exactly one needle_pad tissue")
    manual = load_session(MANUAL)
    assert manual.task is None and manual.pipeline == "cooperative"
