"""MeshBoundary's incremental cycle against its from-scratch reference: along seeded random walks
of the shaft over a cavity (slow, fast, and by jumps), every cycle's features are the
reference's, bit for bit, so that every row the reference emits is there, equal to 1e-12, and no
other; the clearance is the exact distance of the shaft's samples to the wall whenever it is
within the threshold."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.mesh import MeshQuery
from core.so3 import skew
from sims.phantoms import sinus_cavity
from teleop.controller import MeshBoundary

CAVITY = sinus_cavity(seed=2, subdivisions=4)  # 5,120 triangles facing into the cavity, ~30 mm
CENTROIDS = CAVITY.vertices[CAVITY.triangles].mean(axis=1)
# The tool's motion per cycle (m): still, the session's pace, fast (10 m/s), and jumps across.
STEPS = (0.0, 5e-6, 1e-4, 0.01)


def walk(seed: int, cycles: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(tip, unit axis) per cycle: the tip moves toward waypoints 0.2-3 mm inside the wall
    (over random triangles near the last), each leg at one pace of STEPS, the axis turning."""
    rng = np.random.default_rng(seed)
    triangle = int(rng.integers(len(CENTROIDS)))
    tip = CENTROIDS[triangle] + CAVITY.face_normals[triangle] * 0.001
    axis = rng.normal(size=3)
    poses = []
    while len(poses) < cycles:
        near = np.argsort(np.linalg.norm(CENTROIDS - CENTROIDS[triangle], axis=1))[:40]
        triangle = int(rng.choice(near)) if rng.random() < 0.9 else int(rng.integers(len(CENTROIDS)))
        goal = CENTROIDS[triangle] + CAVITY.face_normals[triangle] * rng.uniform(0.0002, 0.003)
        step = STEPS[rng.integers(len(STEPS))]
        legs = 1 if step == 0.01 else int(min(60, np.linalg.norm(goal - tip) / max(step, 1e-6)) + 1)
        turn = rng.normal(size=3) * (0.3 if step == 0.01 else 0.02)
        for i in range(1, legs + 1):
            position = tip + (goal - tip) * i / legs if step else tip
            axis = axis + turn / legs
            poses.append((position, axis / np.linalg.norm(axis)))
        tip = poses[-1][0]
    return poses[:cycles]


def reference_rows(boundary: MeshBoundary, tip: np.ndarray, axis: np.ndarray) -> tuple:
    """The rows written from `reference_features`, plainly: [n, d n^T [axis]x] / norm and
    (margin - clearance) / norm; with the triangles."""
    triangles, distances, points = boundary.reference_features(
        SimpleNamespace(tip_position=tip, tool_axis=axis)
    )
    normals = boundary.mesh.face_normals[triangles]
    rows = np.hstack((normals, distances[:, None] * (normals @ skew(axis))))
    norms = np.linalg.norm(rows, axis=1)
    clearance = np.einsum("ij,ij->i", normals, points) - boundary.mesh.face_offsets[triangles]
    return triangles, rows / norms[:, None], (boundary.margin - clearance) / norms


def nearest_distance(points: np.ndarray) -> float:
    query = MeshQuery(CAVITY)
    return min(float(np.linalg.norm(p - query.closest_triangle(p)[0])) for p in points)


@settings(max_examples=12)
@given(seed=st.integers(0, 2**32 - 1), shaft=st.sampled_from([0.0, 0.01, 0.03]))
def test_incremental_rows_are_the_reference_rows(seed: int, shaft: float) -> None:
    boundary = MeshBoundary("walls", CAVITY.vertices, CAVITY.triangles, shaft, max_rows=8)
    coefficients, bound = np.zeros((8, 6)), np.zeros(8)
    for tip, axis in walk(seed, 150):
        state = SimpleNamespace(tip_position=tip, tool_axis=axis)
        count = boundary.write(state, coefficients, bound)
        triangles, rows, bounds = reference_rows(boundary, tip, axis)
        assert boundary.labels() == tuple(f"walls[triangle {t}]" for t in triangles.tolist())
        assert count == len(triangles) <= 8
        np.testing.assert_allclose(coefficients[:count], rows, rtol=0, atol=1e-12)
        np.testing.assert_allclose(bound[:count], bounds, rtol=0, atol=1e-12)
        closest = nearest_distance(boundary.sample_points(state))
        if closest < boundary.threshold:  # a sample within reach of the wall: measured exactly
            assert boundary.clearance == pytest.approx(closest, abs=1e-12)
        else:
            assert boundary.clearance >= boundary.threshold


def test_the_walk_exercises_every_path() -> None:
    """The walks above are not vacuous: rows on the tip and along the shaft, cycles where the
    far points are skipped, full checks after jumps, several rows merged from several points."""
    boundary = MeshBoundary("walls", CAVITY.vertices, CAVITY.triangles, 0.03)
    skipped = full = several = shaft_rows = 0
    for tip, axis in walk(7, 1500):
        travel = boundary._travel + 1.0  # inf stays inf: a first cycle
        triangles, distances, _ = boundary.features(SimpleNamespace(tip_position=tip, tool_axis=axis))
        full += boundary._travel == 0.0
        skipped += boundary._travel > 0.0 and travel < np.inf
        several += len(set(distances.tolist())) > 1
        shaft_rows += bool(distances.any())
        expected = boundary.reference_features(SimpleNamespace(tip_position=tip, tool_axis=axis))
        np.testing.assert_array_equal(triangles, expected[0])
        np.testing.assert_array_equal(distances, expected[1])
    assert min(skipped, full, several, shaft_rows) > 20, (skipped, full, several, shaft_rows)
