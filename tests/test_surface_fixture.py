"""Surface following (slide 105) on a plane, a sphere and triangle meshes (the mesh itself and its
queries: tests/test_mesh.py)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import vector3
from hypothesis import given, settings
from hypothesis import strategies as st

from compliance import FixtureError, MeshSurface, Plane, Sphere, SurfaceFixture, lumpy_sphere

STIFFNESS, BIAS, DAMPING = 400.0, 0.05, 1.5
REST = (np.eye(3), np.zeros(3), np.zeros(3))


def fixture_on(surface) -> SurfaceFixture:
    return SurfaceFixture("surface", surface, stiffness=STIFFNESS, bias=BIAS, damping=DAMPING)


@pytest.mark.parametrize("depth", [1e-4, 1e-3, 4e-3])
def test_plane_restores_with_stiffness_times_depth_and_biases_from_above(depth: float) -> None:
    normal = np.array([0.0, 0.6, 0.8])
    plane = Plane([0.0, 0.0, 0.01], normal)
    on_surface = np.array([0.02, -0.01, 0.01 + 0.01 * 0.75])  # n . (p - p0) = 0
    fixture = fixture_on(plane)
    below = fixture.evaluate(on_surface - depth * normal, np.eye(3), np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(below, np.r_[STIFFNESS * depth * normal, 0, 0, 0], atol=1e-12)
    above = fixture.evaluate(on_surface + depth * normal, *REST)
    np.testing.assert_allclose(above, np.r_[-BIAS * normal, 0, 0, 0], atol=1e-12)
    # Damping only against motion into the surface, on the penetrating side.
    pushing = fixture.evaluate(on_surface - depth * normal, np.eye(3), -0.01 * normal, np.zeros(3))
    np.testing.assert_allclose(pushing[:3], (STIFFNESS * depth + DAMPING * 0.01) * normal, atol=1e-12)
    # Tangential motion is free.
    sliding = fixture.evaluate(on_surface - depth * normal, np.eye(3), np.array([0.1, 0, 0]), np.zeros(3))
    np.testing.assert_allclose(sliding[:3], STIFFNESS * depth * normal, atol=1e-12)


@given(direction=vector3, depth=st.floats(-0.003, 0.003))
def test_sphere_restores_along_the_radius(direction, depth) -> None:
    if np.linalg.norm(direction) < 1e-3 or abs(depth) < 1e-9:
        return
    normal = direction / np.linalg.norm(direction)
    sphere = Sphere([0.001, 0.002, -0.003], 0.012)
    point = sphere.center + (sphere.radius + depth) * normal
    wrench = fixture_on(sphere).evaluate(point, *REST)
    expected = -STIFFNESS * depth * normal if depth < 0 else -BIAS * normal
    np.testing.assert_allclose(wrench[:3], expected, atol=1e-12)
    assert not np.any(wrench[3:])


def test_sphere_centre_is_defined() -> None:
    wrench = fixture_on(Sphere([0, 0, 0], 0.01)).evaluate(np.zeros(3), *REST)
    np.testing.assert_allclose(wrench[:3], [0, 0, STIFFNESS * 0.01], atol=1e-12)


SMALL_MESH = lumpy_sphere(0.01, 8, 12, amplitude=0.2, lobes=3)
SMALL_SURFACE = MeshSurface(SMALL_MESH)
LARGE_MESH = lumpy_sphere(0.012, 72, 72, amplitude=0.0)


def test_large_mesh_restores_with_stiffness_times_depth() -> None:
    assert len(LARGE_MESH.triangles) >= 10_000
    fixture = fixture_on(MeshSurface(LARGE_MESH))
    rng = np.random.default_rng(7)
    for triangle in rng.choice(len(LARGE_MESH.triangles), size=50, replace=False):
        corners = LARGE_MESH.vertices[LARGE_MESH.triangles[triangle]]
        centroid = corners.mean(axis=0)
        normal = LARGE_MESH.face_normals[triangle]
        # Within a fifth of the inradius the face itself is the closest feature, on any convex mesh.
        area = 0.5 * np.linalg.norm(np.cross(corners[1] - corners[0], corners[2] - corners[0]))
        inradius = 2 * area / sum(np.linalg.norm(corners[i] - corners[i - 1]) for i in range(3))
        for depth in (0.02 * inradius, 0.2 * inradius):
            inside = fixture.evaluate(centroid - depth * normal, *REST)
            np.testing.assert_allclose(inside[:3], STIFFNESS * depth * normal, atol=1e-9)
            outside = fixture.evaluate(centroid + depth * normal, *REST)
            np.testing.assert_allclose(outside[:3], -BIAS * normal, atol=1e-9)


def test_generated_mesh_is_closed() -> None:
    edges = np.sort(LARGE_MESH.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, uses = np.unique(edges, axis=0, return_counts=True)
    assert set(uses.tolist()) == {2}  # every edge between exactly two triangles


def test_mesh_normals_point_outward() -> None:
    centroids = LARGE_MESH.vertices[LARGE_MESH.triangles].mean(axis=1)
    assert np.all(np.sum(centroids * LARGE_MESH.face_normals, axis=1) > 0)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1), count=st.integers(1, 30), timeout=st.one_of(st.none(), st.integers(0, 40))
)
def test_surface_vectorised_equals_looped(seed, count, timeout) -> None:
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(count, 3)) * 0.012
    R = np.array([pin.exp3(rng.normal(size=3)) for _ in range(count)])
    V, W = rng.normal(size=(count, 3)) * 0.01, rng.normal(size=(count, 3))
    for surface in (Plane([0, 0, 0.001], [0.1, 0.2, 1.0]), Sphere([0, 0, 0], 0.01), SMALL_SURFACE):
        kwargs = dict(stiffness=STIFFNESS, bias=BIAS, damping=DAMPING, timeout_cycles=timeout)
        looped_fixture = SurfaceFixture("a", surface, **kwargs)
        batched_fixture = SurfaceFixture("b", surface, **kwargs)
        looped = np.array([looped_fixture.evaluate(P[i], R[i], V[i], W[i]) for i in range(count)])
        np.testing.assert_allclose(batched_fixture.evaluate_many(P, R, V, W), looped, atol=1e-12)


def test_surface_parameters_are_validated() -> None:
    with pytest.raises(FixtureError, match="stiffness"):
        SurfaceFixture("s", Plane([0, 0, 0], [0, 0, 1]), stiffness=-1.0)
    with pytest.raises(ValueError, match="normal"):
        Plane([0, 0, 0], [0, 0, 0])
    with pytest.raises(FixtureError, match="radius"):
        Sphere([0, 0, 0], 0.0)
    with pytest.raises(FixtureError, match="latitudes"):
        lumpy_sphere(0.01, 2, 8)
