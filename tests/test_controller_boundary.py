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
    (margin - clearance) / norm at the end of the sample's segment [d, d + 2 mm] (cut at the
    shaft's end) where the plane is nearest: d + 2 mm where n . axis > 0; with the triangles."""
    triangles, distances, points = boundary.reference_features(
        SimpleNamespace(tip_position=tip, tool_axis=axis)
    )
    normals = boundary.mesh.face_normals[triangles]
    toward = normals @ axis > 0.0
    shift = np.minimum(0.002, boundary.samples[-1] - distances) * toward  # spacing 2 mm: a multiple
    distances, points = distances + shift, points - shift[:, None] * axis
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


def tilted_grid(n: int = 12) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A flat n x n grid (20 mm) tilted out of the axes: vertices, triangles and the normal.
    Coplanar one-rings tie their clearances up to rounding, so any other rounding of them than
    the reference's (matmul against einsum) orders and prunes them differently."""
    xs, ys = np.meshgrid(np.linspace(-0.01, 0.01, n), np.linspace(-0.01, 0.01, n))
    flat = np.stack([xs.ravel(), ys.ravel(), np.zeros(n * n)], axis=1)
    c, s = np.cos(0.37), np.sin(0.37)
    rotation = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    vertices = flat @ rotation.T + np.array([0.001, 0.002, 0.05])
    cells = [
        (i * n + j, i * n + j + 1, (i + 1) * n + j, (i + 1) * n + j + 1)
        for i in range(n - 1)
        for j in range(n - 1)
    ]
    triangles = np.array([t for a, b, c_, d in cells for t in ((a, b, d), (a, d, c_))])
    return vertices, triangles, rotation[:, 2]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_incremental_rows_on_a_flat_mesh_are_the_reference_rows(seed: int) -> None:
    """On a tilted flat grid, along slow walks 1 mm over it: features, labels and rows bit for
    bit the reference's."""
    vertices, triangles, normal = tilted_grid()
    rng = np.random.default_rng(seed)
    for _ in range(10):
        boundary = MeshBoundary("walls", vertices, triangles, 0.0, max_rows=8)
        coefficients, bound = np.zeros((8, 6)), np.zeros(8)
        tip = vertices[rng.integers(len(vertices))] * 0.7 + 0.3 * vertices.mean(axis=0) + normal * 0.001
        for _ in range(40):
            tip = tip + rng.normal(size=3) * 2e-5
            state = SimpleNamespace(tip_position=tip, tool_axis=normal)
            count = boundary.write(state, coefficients, bound)
            features = boundary.features(state)
            expected = boundary.reference_features(state)
            for found, reference in zip(features, expected, strict=True):
                np.testing.assert_array_equal(found, reference)
            triangles_, rows, bounds = reference_rows(boundary, tip, normal)
            assert boundary.labels() == tuple(f"walls[triangle {t}]" for t in triangles_.tolist())
            assert count == len(triangles_) > 0
            np.testing.assert_array_equal(coefficients[:count], rows)
            np.testing.assert_array_equal(bound[:count], bounds)


def test_a_diverged_tip_gives_the_reference_features_then_and_after() -> None:
    """A huge finite, infinite or nan tip (a diverged simulation): the reference's features
    (none), no exception (no OverflowError from floats, no poisoned warm start), and the
    reference's features again once the tip is back."""
    boundary = MeshBoundary("walls", CAVITY.vertices, CAVITY.triangles, 0.03)
    near_wall = [(tip, axis) for tip, axis in walk(3, 40)]
    far = [
        np.array([1e160, 0.0, 0.0]),
        np.array([1e160, 0.0, 0.0]),
        np.array([np.inf, 0, 0]),
        np.full(3, np.nan),
    ]
    tips = [*near_wall[:20], *((tip, near_wall[0][1]) for tip in far), *near_wall[20:]]
    for tip, axis in tips:
        state = SimpleNamespace(tip_position=tip, tool_axis=axis)
        features = boundary.features(state)
        for found, reference in zip(features, boundary.reference_features(state), strict=True):
            np.testing.assert_array_equal(found, reference)
    assert len(features[0]) > 0  # back near the wall, rows again


def test_ring_clearances_round_as_merge_rounds_them() -> None:
    """`_near`'s einsum("ij,j->i", normals, point) is merge's einsum("ij,ij->i") over the point
    repeated, bit for bit (matmul is not: an ulp apart in most rings)."""
    rng = np.random.default_rng(0)
    for _ in range(5000):
        normals = rng.normal(size=(int(rng.integers(1, 40)), 3))
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        point = rng.normal(size=3) * rng.choice([1e-3, 0.03, 1.0])
        repeated = np.repeat(point[None], len(normals), axis=0)
        np.testing.assert_array_equal(
            np.einsum("ij,j->i", normals, point), np.einsum("ij,ij->i", normals, repeated)
        )


def holed_roof(radius: float) -> tuple[np.ndarray, np.ndarray]:
    """A roof 4 mm thick (two flat 1 mm grids, z = 0 and z = 0.004, 20 mm square), opened by
    `open_port` around the z axis from (0, 0, -0.001) at `radius`: vertices and triangles."""
    from core.mesh import TriangleMesh
    from sims.phantoms import open_port

    xs, ys = np.meshgrid(np.linspace(-0.01, 0.01, 21), np.linspace(-0.01, 0.01, 21))
    grid = np.column_stack((xs.ravel(), ys.ravel(), np.zeros(xs.size)))
    i, j = np.meshgrid(np.arange(20), np.arange(20))
    a = (i * 21 + j).ravel()
    faces = np.vstack((np.column_stack((a, a + 1, a + 22)), np.column_stack((a, a + 22, a + 21))))
    vertices = np.vstack((grid, grid + [0.0, 0.0, 0.004]))
    triangles = np.vstack((faces[:, ::-1], faces + len(grid)))  # the underside faces down
    opened = open_port(
        TriangleMesh(vertices, triangles), np.array([0.0, 0.0, -0.001]), np.array([0, 0, 1.0]), radius
    )
    return opened.vertices, opened.triangles


def test_a_sample_in_the_port_band_gets_the_hand_computed_cylinder_row() -> None:
    """The hole's band runs from the cut (z = -0.001) to the rim's top (z = 0.004: 5 mm along
    the axis). The tip at (2, 0, 2) mm, the shaft rising (axis (0, 0, -1)): samples d = 0 and
    2 mm lie in the band, 2 mm from the axis, clearance R - rho = 1 mm, R - rho - margin =
    0.5 mm < threshold 2 mm: one cylinder row each, n = -rho_hat = (-1, 0, 0), at the sample (its
    segment end as far from the axis; the one at d = 2 mm ends above the top). A shaft point d
    behind the tip moves by dtip - d (w x axis): n . dP = -v_x - d w . (axis x n), axis x n =
    (0, 1, 0), so the row is [-1, 0, 0, 0, -d, 0] / norm, its bound (margin - 1 mm) / norm.
    Samples from d = 4 mm (z = 6 mm) are above the top: free; no mesh row (all past the cut)."""
    vertices, triangles = holed_roof(0.003)
    cut = (np.array([0.0, 0.0, -0.001]), np.array([0.0, 0.0, 1.0]))
    boundary = MeshBoundary("roof", vertices, triangles, 0.01, cut=cut, port_radius=0.003)
    assert boundary._hole[3] == pytest.approx(0.005, abs=1e-15)
    state = SimpleNamespace(tip_position=np.array([0.002, 0.0, 0.002]), tool_axis=np.array([0.0, 0.0, -1.0]))
    coefficients, bound = np.full((boundary.row_count, 6), np.nan), np.full(boundary.row_count, np.nan)
    assert boundary.build(state, coefficients, bound) == 2
    for row, d in enumerate((0.0, 0.002)):
        norm = np.sqrt(1.0 + d * d)
        np.testing.assert_allclose(coefficients[row], np.array([-1.0, 0, 0, 0, -d, 0]) / norm, atol=1e-15)
        assert bound[row] == pytest.approx((0.0005 - 0.001) / norm, abs=1e-15)
    assert boundary.labels() == ("roof[port hole]", "roof[port hole]")
    # on the axis, R - rho - margin = 2.5 mm >= threshold: no row; without port_radius: none either
    assert (
        boundary.build(
            SimpleNamespace(tip_position=np.zeros(3), tool_axis=state.tool_axis), coefficients, bound
        )
        == 0
    )
    plain = MeshBoundary("roof", vertices, triangles, 0.01, cut=cut)
    assert plain.build(state, coefficients, bound) == 0


def test_a_port_radius_the_mesh_was_not_opened_by_is_refused() -> None:
    """Kept vertices 3 mm from the axis, in the band, lie inside a 3.5 mm cylinder."""
    vertices, triangles = holed_roof(0.003)
    cut = (np.array([0.0, 0.0, -0.001]), np.array([0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="inside port_radius"):
        MeshBoundary("roof", vertices, triangles, 0.01, cut=cut, port_radius=0.0035)
