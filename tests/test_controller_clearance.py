"""MeshBoundary's clearance: the shaft's distance to the mesh in the last cycle, by hand on a
flat floor."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from teleop.controller import MeshBoundary

FLOOR = np.array([[-0.5, -0.5, 0.0], [0.5, -0.5, 0.0], [0.5, 0.5, 0.0], [-0.5, 0.5, 0.0]])  # z = 0, m
TRIANGLES = np.array([[0, 1, 2], [0, 2, 3]])  # counter-clockwise from above: facing +z


def cycle(boundary: MeshBoundary, tip: list[float], axis: list[float]) -> int:
    """One cycle's rows with the tip at `tip` and the tool axis `axis` (shaft points behind
    the tip, along -axis); returns the row count."""
    state = SimpleNamespace(tip_position=np.array(tip), tool_axis=np.array(axis))
    rows = boundary.row_count
    return boundary.write(state, np.zeros((rows, 6)), np.zeros(rows))


def test_clearance_is_the_nearest_shaft_point_distance() -> None:
    boundary = MeshBoundary("floor", FLOOR, TRIANGLES, shaft_length=0.03, threshold=0.002)
    assert math.isnan(boundary.clearance)  # before the first cycle
    # Pointing down, 1 mm above the floor: the tip is the nearest shaft point.
    assert cycle(boundary, [0.1, 0.0, 0.001], [0.0, 0.0, -1.0]) == 1
    assert boundary.clearance == pytest.approx(0.001, abs=1e-12)
    # Lying flat, 0.4 mm above it: every sample point is 0.4 mm away.
    cycle(boundary, [0.1, 0.0, 0.0004], [1.0, 0.0, 0.0])
    assert boundary.clearance == pytest.approx(0.0004, abs=1e-12)


def test_clearance_far_from_the_mesh_needs_no_query_and_stays_exact_at_rest() -> None:
    boundary = MeshBoundary("floor", FLOOR, TRIANGLES, shaft_length=0.03, threshold=0.002)
    cycle(boundary, [0.0, 0.0, 0.001], [0.0, 0.0, -1.0])
    assert cycle(boundary, [0.0, 0.0, 0.1], [0.0, 0.0, -1.0]) == 0  # moved 99 mm: queried
    assert boundary.clearance == pytest.approx(0.1, abs=1e-12)
    cycle(boundary, [0.0, 0.0, 0.1], [0.0, 0.0, -1.0])  # not moved: no point needs a query
    assert boundary.clearance == pytest.approx(0.1, abs=1e-12)
    # Moved 10 mm up without a query: the bound is last distance minus motion, 0.09 m.
    cycle(boundary, [0.0, 0.0, 0.11], [0.0, 0.0, -1.0])
    assert boundary.clearance == pytest.approx(0.09, abs=1e-12)


def test_a_row_holds_its_samples_segment_where_the_shaft_runs_toward_the_wall() -> None:
    """The shaft runs down toward the floor behind the tip (axis (0.6, 0, 0.8)): its last sample
    (10 mm behind the tip, 1.5 mm over the floor) stands for the shaft to its end at 11 mm,
    0.8 mm lower; the row is written there: [n, d n^T [a]x] / norm with n^T [a]x = (n x a)^T =
    (0, 0.6, 0), d = 11 mm, and bound (margin - 0.7 mm) / norm."""
    boundary = MeshBoundary("floor", FLOOR, TRIANGLES, shaft_length=0.011, threshold=0.002)
    axis = np.array([0.6, 0.0, 0.8])
    tip = np.array([0.0, 0.0, 0.0015]) + 0.010 * axis
    coefficients, bound = np.zeros((boundary.row_count, 6)), np.zeros(boundary.row_count)
    state = SimpleNamespace(tip_position=tip, tool_axis=axis)
    assert boundary.write(state, coefficients, bound) == 1
    norm = math.sqrt(1.0 + (0.6 * 0.011) ** 2)
    np.testing.assert_allclose(coefficients[0], np.array([0, 0, 1, 0, 0.6 * 0.011, 0]) / norm, atol=1e-12)
    assert bound[0] == pytest.approx((0.0005 - 0.0007) / norm, abs=1e-12)


def test_a_sample_past_the_cut_gives_no_row_but_its_distance() -> None:
    """A cut (a port's plane: x > 0.1 m is out of the anatomy): the tip 1 mm over the floor gives
    its row inside, none past the cut; the clearance is 1 mm either way."""
    cut = (np.array([0.1, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    boundary = MeshBoundary("floor", FLOOR, TRIANGLES, shaft_length=0.0, threshold=0.002, cut=cut)
    assert cycle(boundary, [0.05, 0.0, 0.001], [0.0, 0.0, -1.0]) == 1
    assert boundary.clearance == pytest.approx(0.001, abs=1e-15)
    assert cycle(boundary, [0.2, 0.0, 0.001], [0.0, 0.0, -1.0]) == 0
    assert boundary.clearance == pytest.approx(0.001, abs=1e-15)
