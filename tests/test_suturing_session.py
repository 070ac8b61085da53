"""The suturing session (configs/sessions/suturing_fixtures.yaml): the task's phase in the trace every
tick and each change an event; the needle pad's and the task's configuration errors."""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from core.config import ConfigError
from teleop.session.config import load_session, load_session_document
from teleop.session.runner import run_session
from teleop.study.metrics_suturing import task_completed
from teleop.study.record import TrialRecord
from teleop.task.sequence import task_figures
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
    # stopped in the yaw: a warning at the last tick names the phase and its unmet condition
    assert events[-1] == (
        1499,
        "task: stopped in phase 'yaw', its condition unmet: needle axis within 0.5 deg of"
        " (-0.9659, -0.2587, 0.0000)",
    )
    assert summary["task_phase"] == "yaw" and summary["task_completed"] is False
    record = TrialRecord.read(trace, summary, load_session(FIXTURES))
    assert task_completed(record) == 0.0
    assert task_completed(dataclasses.replace(record, summary={"task_completed": True})) == 1.0
    assert math.isnan(task_completed(dataclasses.replace(record, summary={"task_completed": None})))
    assert task_figures(None) == {"task_phase": None, "task_completed": None}  # the manual arm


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


def test_default_band_and_reach_load_and_a_band_below_the_reach_is_refused() -> None:
    """The docstring's example, `{kind: suture, button_segment: 16}`, loads with the defaults
    (band 1e-4 >= reach 5e-5); a band below the reach is a ConfigError at task.band."""
    document = _document(FIXTURES)
    document["task"] = {"kind": "suture", "button_segment": 16}
    params = load_session_document(document, str(FIXTURES)).task.params
    assert (params.band, params.reach) == (1e-4, 5e-5)
    narrow = copy.deepcopy(document)
    narrow["task"].update(band=4e-5)
    _refused(narrow, r"task.band.*4e-05.*a band at least the reach \(5e-05 m\)")


def test_pad_refuses_a_needle_that_cannot_make_the_bite_or_a_tiny_chord() -> None:
    """8 mm between the marked points, r = 8 mm: the bite spans 2 asin(8 / 16) = 60 degrees of
    the needle's circle; a 10 degree needle is refused at its arc_deg, a 60.5 one is not. Points
    1 nm apart are refused at the exit (below 1 mm)."""
    document = _document(FIXTURES)
    short = copy.deepcopy(document)
    short["sim"]["tissue"]["needle"]["arc_deg"] = 10.0
    _refused(short, r"sim.tissue.needle.arc_deg.*an arc above 60 deg")
    enough = copy.deepcopy(document)
    enough["sim"]["tissue"]["needle"]["arc_deg"] = 60.5
    load_session_document(enough, str(FIXTURES))
    tiny = copy.deepcopy(document)
    tiny["sim"]["tissue"]["exit"] = list(tiny["sim"]["tissue"]["entry"])
    tiny["sim"]["tissue"]["exit"][0] += 1e-9
    _refused(tiny, r"sim.tissue.exit.*0.001 m <= d")
