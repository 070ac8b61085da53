"""FixtureSet: sums, enable/disable by name, independent timeouts, vectorised == looped."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import rotation_about

from compliance import (
    FixtureError,
    FixtureSet,
    line_guidance,
    orientation_guidance,
    plane_forbidden_region,
    point_attractor,
)


def library_set(timeouts=(None, None, None, None)) -> FixtureSet:
    return FixtureSet(
        [
            point_attractor(
                "home", [0.0, 0.0, 0.01], stiffness=100.0, damping=1.0, timeout_cycles=timeouts[0]
            ),
            line_guidance("line", [0, 0, 0], [0, 0, 1], stiffness=200.0, timeout_cycles=timeouts[1]),
            plane_forbidden_region(
                "wall", [0, 0, -0.002], [0, 0, 1], stiffness=1000.0, timeout_cycles=timeouts[2]
            ),
            orientation_guidance("axis", [0, 0, 1], stiffness=0.5, timeout_cycles=timeouts[3]),
        ]
    )


def test_library_fixtures_do_what_their_names_say() -> None:
    p = np.array([0.001, -0.002, -0.003])
    rotation = rotation_about("x", 0.2)
    fixtures = library_set()
    home, line, wall, axis = (
        fixtures[name].evaluate(p, rotation, np.zeros(3), np.zeros(3)) for name in fixtures.names
    )
    np.testing.assert_allclose(home[:3], -100.0 * (p - [0, 0, 0.01]), atol=1e-12)
    np.testing.assert_allclose(line[:3], [-200.0 * 0.001, 200.0 * 0.002, 0.0], atol=1e-12)  # free along z
    np.testing.assert_allclose(wall[:3], [0, 0, 1000.0 * 0.001], atol=1e-12)
    assert not np.any(wall[3:])
    free_above = fixtures["wall"].evaluate(np.array([0, 0, 0.0]), np.eye(3), np.zeros(3), np.zeros(3))
    assert not np.any(free_above)
    # A tilt about x by 0.2 rad is resisted; a spin about the axis is not.
    np.testing.assert_allclose(axis[3:], [-0.5 * 0.2, 0, 0], atol=1e-12)
    spin = fixtures["axis"].evaluate(p, rotation_about("z", 2.0), np.zeros(3), np.zeros(3))
    assert not np.any(spin)


def test_set_sums_enabled_fixtures_only() -> None:
    p, R, v, w = (
        np.array([0.001, 0.002, -0.004]),
        rotation_about("y", 0.3),
        np.array([0.0, 0.01, 0.0]),
        np.zeros(3),
    )
    parts = library_set()
    expected = sum(fixture.evaluate(p, R, v, w) for fixture in parts)
    fixtures = library_set()
    np.testing.assert_allclose(fixtures.evaluate(p, R, v, w), expected, atol=1e-15)
    fixtures.disable("line")
    assert not fixtures.is_enabled("line")
    np.testing.assert_allclose(
        fixtures.evaluate(p, R, v, w), expected - parts["line"].evaluate(p, R, v, w), atol=1e-15
    )
    fixtures.enable("line")
    np.testing.assert_allclose(fixtures.evaluate(p, R, v, w), expected, atol=1e-15)
    with pytest.raises(FixtureError, match="no fixture named"):
        fixtures.disable("lien")


def test_timeouts_are_independent_and_disabled_fixtures_do_not_count_down() -> None:
    fixtures = library_set(timeouts=(2, 5, None, 0))
    fixtures.disable("line")
    p = np.array([0.001, 0.0, 0.0])
    for _ in range(3):
        fixtures.evaluate(p, np.eye(3), np.zeros(3), np.zeros(3))
    assert [f.remaining_cycles for f in fixtures] == [0, 5, None, 0]
    # After home expired only the wall could act; p is on the free side of it.
    assert not np.any(fixtures.evaluate(p, np.eye(3), np.zeros(3), np.zeros(3)))


def test_set_vectorised_equals_looped() -> None:
    rng = np.random.default_rng(3)
    count = 25
    P, V, W = rng.normal(size=(count, 3)) * 0.005, rng.normal(size=(count, 3)), rng.normal(size=(count, 3))
    R = np.array([rotation_about("x", a) @ rotation_about("y", b) for a, b in rng.normal(size=(count, 2))])
    looped_set, batched_set = library_set((10, None, 30, 5)), library_set((10, None, 30, 5))
    looped = np.array([looped_set.evaluate(P[i], R[i], V[i], W[i]) for i in range(count)])
    np.testing.assert_allclose(batched_set.evaluate_many(P, R, V, W), looped, atol=1e-12)
    assert [f.remaining_cycles for f in batched_set] == [f.remaining_cycles for f in looped_set]


def test_duplicate_names_are_rejected() -> None:
    with pytest.raises(FixtureError, match="unique"):
        FixtureSet(
            [point_attractor("a", [0, 0, 0], stiffness=1.0), point_attractor("a", [0, 0, 0], stiffness=1.0)]
        )
