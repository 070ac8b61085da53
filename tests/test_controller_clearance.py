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
