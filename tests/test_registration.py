"""Point-based rigid registration (core/registration.py): exact recovery, a proper rotation, and
the error statistics of Fitzpatrick, West and Maurer against Monte Carlo."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from core.registration import (
    expected_fre,
    expected_tre,
    fiducial_registration_error,
    register_points,
)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(3, 12), scale=st.sampled_from([0.01, 0.1, 1.0]))
def test_noise_free_fiducials_give_the_transform_back(seed: int, count: int, scale: float) -> None:
    rng = np.random.default_rng(seed)
    model = rng.normal(0.0, scale, (count, 3))
    rotation = Rotation.random(random_state=rng).as_matrix()
    translation = rng.normal(0.0, 0.1, 3)
    found = register_points(model, model @ rotation.T + translation)
    np.testing.assert_allclose(found.rotation, rotation, rtol=0, atol=1e-12)
    np.testing.assert_allclose(found.translation, translation, rtol=0, atol=1e-12)
    assert fiducial_registration_error(found, model, model @ rotation.T + translation) < 1e-12 * scale


def test_a_mirrored_set_still_gets_a_rotation() -> None:
    # The unconstrained SVD solution of a mirror image is a reflection (det -1): guarded.
    model = np.array([[0.0, 0, 0], [0.05, 0, 0], [0, 0.03, 0], [0, 0, 0.02], [0.01, 0.02, 0.03]])
    mirrored = model * np.array([-1.0, 1.0, 1.0])
    found = register_points(model, mirrored)
    assert np.linalg.det(found.rotation) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(found.rotation @ found.rotation.T, np.eye(3), atol=1e-12)


def test_collinear_or_malformed_fiducials_are_refused() -> None:
    line = np.outer(np.arange(4.0), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="collinear"):
        register_points(line, line)
    with pytest.raises(ValueError, match="N >= 3"):
        register_points(np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="finite"):
        register_points(np.full((3, 3), np.nan), np.zeros((3, 3)))


def test_fre_and_tre_follow_their_expectations() -> None:
    # 4000 registrations of 6 fiducials with 0.3 mm per axis: the mean FRE^2 is (1 - 2/N) FLE^2
    # (exact for this estimator to first order); TRE^2 at a target off the fiducials' centroid
    # meets the first-order formula.
    rng = np.random.default_rng(11)
    sigma, trials = 0.0003, 4000
    fiducials = np.array(
        [[0.04, 0, 0], [-0.04, 0, 0], [0, 0.05, 0], [0, -0.05, 0], [0, 0, 0.03], [0.02, 0.02, -0.03]]
    )
    targets = np.array([[0.0, 0.0, 0.0], [0.06, 0.01, 0.02]])
    fre2, tre2 = [], []
    for _ in range(trials):
        measured = fiducials + rng.normal(0.0, sigma, fiducials.shape)
        found = register_points(fiducials, measured)
        fre2.append(fiducial_registration_error(found, fiducials, measured) ** 2)
        tre2.append(np.sum((found.apply(targets) - targets) ** 2, axis=1))
    assert np.sqrt(np.mean(fre2)) == pytest.approx(expected_fre(sigma, len(fiducials)), rel=0.02)
    np.testing.assert_allclose(
        np.sqrt(np.mean(tre2, axis=0)), expected_tre(sigma, fiducials, targets), rtol=0.05
    )


# --- a session registered through its fiducials --------------------------------------------


def _skull(tmp_path, registration):
    from conftest import session_variant

    from teleop.session import load_session

    changes = {} if registration is None else {"sim.registration": registration}
    return load_session(session_variant(tmp_path, "skull_path_tracing", changes, f"skull_{id(registration)}"))


def test_the_controller_guides_along_the_registered_wire(tmp_path) -> None:
    from sims.registration import RegistrationParams, register_phantom
    from teleop.session import run_session
    from teleop.trace import read_trace

    exact = _skull(tmp_path, None)
    registered = _skull(tmp_path, {"fiducial_error": 0.0003, "seed": 2})
    perfect = _skull(tmp_path, {"fiducial_error": 0.0, "seed": 0})
    runs = {}
    for name, config in (("exact", exact), ("registered", registered), ("perfect", perfect)):
        summary = run_session(config, tmp_path / f"{name}.rrd", duration=2.0)
        runs[name] = summary, read_trace(summary["trace"])["task/path_distance"][1][:, 0]
    # The summary's figures are the registration of the seeded touches.
    expected = register_phantom(exact.sim.phantom_geometry(), RegistrationParams(0.0003, 2))
    summary = runs["registered"][0]
    assert summary["registration_fre_m"] == expected.fre
    assert (summary["registration_tre_rms_m"], summary["registration_tre_max_m"]) == (
        expected.tre_rms,
        expected.tre_max,
    )
    assert runs["exact"][0]["registration_fre_m"] is None
    # A perfect registration guides as the truth does; a 0.3 mm one moves the guided curve off
    # the true wire, and the tip with it (the distance is to the true wire).
    np.testing.assert_allclose(runs["perfect"][1], runs["exact"][1], rtol=0, atol=1e-9)
    assert runs["registered"][1][300:].max() > runs["exact"][1][300:].max() + 1e-5


def test_a_registration_without_fiducials_is_refused(tmp_path) -> None:
    from conftest import session_variant

    from core.config import ConfigError
    from teleop.session import load_session

    path = session_variant(tmp_path, "membrane_peel", {"sim.registration": {"fiducial_error": 0.0003}})
    with pytest.raises(ConfigError) as refused:
        load_session(path)
    assert refused.value.key == "sim.registration"
    bad = session_variant(
        tmp_path, "skull_path_tracing", {"sim.registration": {"fiducial_error": -1.0}}, "bad"
    )
    with pytest.raises(ConfigError) as refused:
        load_session(bad)
    assert refused.value.key == "sim.registration.fiducial_error"


def test_a_hand_written_curve_is_measured_where_it_is(tmp_path) -> None:
    # A world-frame `curve` constraint is not registered: registering the phantom changes
    # nothing of a session guided by one, its path distance included (review: the curve was
    # moved back by the registration's inverse, and the distance came out 3.6 x larger). The
    # operator's script is hand-written too: one that traces the wire would trace the
    # registered model, which the operator sees (docs/operator.md), and differ on purpose.
    from conftest import session_variant

    from teleop.session import load_session, run_session
    from teleop.trace import read_trace

    geometry = load_session(
        session_variant(tmp_path, "skull_path_tracing", {}, "exact")
    ).sim.phantom_geometry()
    wire, centre = geometry["wire"], geometry["vertices"].mean(axis=0)
    curve = wire + 0.003 * (wire - centre) / np.linalg.norm(wire - centre, axis=1, keepdims=True)
    changes = {
        "controller.constraints": [
            {"kind": "curve", "name": "written", "points": curve.tolist(), "tolerance": 5e-5}
        ],
        "operator.script": [{"hold": 0.1}, {"move_by": [0.03, 0.004, 0.0], "speed": 0.005}],
    }
    registered = {**changes, "sim.registration": {"fiducial_error": 0.0003, "seed": 2}}
    distances = []
    for stem, variant in (("plain", changes), ("registered", registered)):
        config = load_session(session_variant(tmp_path, "skull_path_tracing", variant, stem))
        summary = run_session(config, tmp_path / f"{stem}.rrd", duration=0.5)
        distances.append(read_trace(summary["trace"])["task/path_distance"][1])
    np.testing.assert_array_equal(distances[0], distances[1])
    none = session_variant(tmp_path, "skull_path_tracing", {"sim.registration": None}, "none")
    assert load_session(none).sim.registration is None  # null: no registration
