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
        " (-0.9661, -0.2582, 0.0061)",  # the registered bite axis (true: -0.9659, -0.2587, 0)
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
    no_pad["sim"]["registration"] = None  # a slab has no fiducials: that refusal comes first
    _refused(no_pad, r"task.kind.*exactly one needle_pad tissue")
    manual = load_session(MANUAL)
    assert manual.task is None and manual.pipeline == "cooperative"


def _targets(task, constraints) -> dict[str, np.ndarray]:
    """What the fixtures aim at: the approach line's point and direction, the yaw's stay point,
    and the point the approach's condition waits for."""
    line, yaw_stay = constraints.phases[0][0].constraint, constraints.phases[1][0].constraint
    return {
        "line_point": line.point,
        "line_direction": line.direction,
        "stay": yaw_stay.point,
        "reached": task.phases[0].until.point,
    }


def test_fixtures_aim_at_the_registered_points_and_the_metrics_at_the_true_ones() -> None:
    """With `sim.registration`, the fixtures' entry and normal are the registered transform of
    the true ones: the pad's 4 fiducials touched with the seeded noise (N(0, sigma) per axis
    from `default_rng(seed)`, as sims/registration.py) and registered by hand (Arun/Horn: the
    SVD of the centred sets); without one, the true points. The pad the metrics read is the
    true one either way."""
    document = _document(FIXTURES)
    registered = load_session_document(document, str(FIXTURES))
    sigma, seed = document["sim"]["registration"]["fiducial_error"], document["sim"]["registration"]["seed"]
    pad = registered.sim.tissues[0]
    fiducials = np.asarray(document["sim"]["tissue"]["fiducials"])
    touched = fiducials + np.random.default_rng(seed).normal(0.0, sigma, fiducials.shape)
    a, b = fiducials - fiducials.mean(axis=0), touched - touched.mean(axis=0)
    u, _, vt = np.linalg.svd(b.T @ a)
    rotation = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    translation = touched.mean(axis=0) - rotation @ fiducials.mean(axis=0)
    entry = rotation @ np.asarray(document["sim"]["tissue"]["entry"]) + translation
    normal = rotation @ np.asarray(document["sim"]["tissue"]["normal"], dtype=float)
    known = registered.sim.known_phantom(None)
    targets = _targets(*registered.task.build(known))
    assert np.linalg.norm(entry - pad.entry) > 1e-5  # the error is there to see
    for key in ("line_point", "stay", "reached"):
        np.testing.assert_allclose(targets[key], entry, atol=1e-12)
    np.testing.assert_allclose(targets["line_direction"], normal, atol=1e-12)
    np.testing.assert_allclose(pad.entry, document["sim"]["tissue"]["entry"], atol=0.0)
    exit_point = rotation @ np.asarray(document["sim"]["tissue"]["exit"]) + translation
    errors = [np.linalg.norm(entry - pad.entry), np.linalg.norm(exit_point - pad.exit)]
    assert known.tre_max == pytest.approx(max(errors), rel=1e-9)  # the TRE at the marked points
    document["sim"]["registration"] = None
    true = load_session_document(document, str(FIXTURES))
    assert true.sim.known_phantom(None) is None
    targets = _targets(*true.task.build(None))
    for key in ("line_point", "stay", "reached"):
        np.testing.assert_array_equal(targets[key], pad.entry)
    np.testing.assert_array_equal(targets["line_direction"], [0.0, 0.0, 1.0])


def test_registration_needs_the_pads_fiducials() -> None:
    document = _document(FIXTURES)
    del document["sim"]["tissue"]["fiducials"]
    _refused(document, r"sim.registration.*a needle_pad with fiducials")
    collinear = _document(FIXTURES)
    collinear["sim"]["tissue"]["fiducials"] = [
        [0.59, 0.0, 0.288525],
        [0.6, 0.0, 0.288525],
        [0.61, 0.0, 0.288525],
    ]
    _refused(collinear, r"sim.tissue.fiducials.*not collinear")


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
