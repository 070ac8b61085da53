"""core.polyline against hand-computed distances and a sampled curve."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.polyline import PolylineDistance, distance_to_polyline

L_SHAPE = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])


def test_distances_by_hand() -> None:
    points = np.array(
        [
            [0.5, 0.3, 0.0],  # above the first segment: 0.3
            [-3.0, 4.0, 0.0],  # beyond the first vertex: |(-3, 4)| = 5
            [1.2, 0.5, 0.0],  # beside the second segment: 0.2
            [2.0, 2.0, 2.0],  # beyond the last vertex (1, 1, 0): sqrt(1 + 1 + 4)
            [1.0, 0.0, 0.0],  # on the corner
        ]
    )
    expected = [0.3, 5.0, 0.2, np.sqrt(6.0), 0.0]
    np.testing.assert_allclose(distance_to_polyline(points, L_SHAPE, chunk=2), expected, atol=1e-15)


coordinates = st.floats(-2.0, 2.0, allow_nan=False)


@settings(max_examples=50)
@given(st.lists(st.tuples(coordinates, coordinates, coordinates), min_size=1, max_size=20))
def test_never_farther_than_a_dense_sampling_of_the_curve(points) -> None:
    points = np.array(points)
    samples = np.concatenate([np.linspace(a, b, 2001) for a, b in itertools.pairwise(L_SHAPE)])
    sampled = np.linalg.norm(points[:, None] - samples[None], axis=2).min(axis=1)
    found = distance_to_polyline(points, L_SHAPE)
    assert np.all(found <= sampled + 1e-12)
    assert np.all(found >= sampled - 1e-3 / 2)  # within half the sampling step of the truth


def test_bad_polylines_are_refused() -> None:
    with pytest.raises(ValueError, match="M >= 2"):
        distance_to_polyline(np.zeros((1, 3)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="same point"):
        distance_to_polyline(np.zeros((1, 3)), np.ones((3, 3)))


vertices = st.lists(st.tuples(coordinates, coordinates, coordinates), min_size=2, max_size=40)


@settings(max_examples=100)
@given(vertices, st.lists(st.tuples(coordinates, coordinates, coordinates), min_size=1, max_size=30))
def test_the_pruned_kernel_agrees_with_the_reference(polyline, points) -> None:
    polyline, points = np.array(polyline), np.array(points)
    if not (np.diff(polyline, axis=0) ** 2).sum(axis=1).any():
        return  # a polyline of one point: refused by both (test_bad_polylines_are_refused)
    np.testing.assert_allclose(
        PolylineDistance(polyline)(points), distance_to_polyline(points, polyline), rtol=0, atol=1e-12
    )


def test_the_pruned_kernel_on_a_long_curve_and_non_finite_points() -> None:
    rng = np.random.default_rng(3)
    curve = np.cumsum(rng.normal(0.0, 1e-3, (400, 3)), axis=0)  # a 400-vertex random walk (m)
    points = curve[rng.integers(0, 400, 250)] + rng.normal(0.0, 2e-3, (250, 3))
    points[7] = np.nan
    expected = distance_to_polyline(points, curve)
    found = PolylineDistance(curve)(points)
    assert np.isnan(found[7]) and np.isnan(expected[7])
    np.testing.assert_allclose(found, expected, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="same point"):
        PolylineDistance(np.ones((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        PolylineDistance(np.array([[0.0, 0, 0], [np.inf, 0, 0]]))
