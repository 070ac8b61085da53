"""Phantoms: a skull with an embedded path wire and fiducials, and a sinus-like cavity mesh.

Meshes are generated procedurally and seeded (icosphere subdivision, then smooth random radial
lumps), returned as `core.mesh.TriangleMesh` for fixtures and constraints, and loadable into
PyBullet as static concave collision meshes (`load_into`).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.mesh import TriangleMesh
from sims.errors import SimError
from sims.world import World

_PHI = (1.0 + 5.0**0.5) / 2.0
_ICOSAHEDRON_VERTICES = np.array(
    [[-1, _PHI, 0], [1, _PHI, 0], [-1, -_PHI, 0], [1, -_PHI, 0], [0, -1, _PHI], [0, 1, _PHI],
     [0, -1, -_PHI], [0, 1, -_PHI], [_PHI, 0, -1], [_PHI, 0, 1], [-_PHI, 0, -1], [-_PHI, 0, 1]],
    dtype=float,
)  # fmt: skip
_ICOSAHEDRON_FACES = np.array(
    [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
     [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
     [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
)  # fmt: skip


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit sphere with 20 * 4^subdivisions outward (counter-clockwise) triangles."""
    vertices = _ICOSAHEDRON_VERTICES / np.linalg.norm(_ICOSAHEDRON_VERTICES, axis=1, keepdims=True)
    faces = _ICOSAHEDRON_FACES.copy()
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate((faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]])), axis=1)
        # One int64 key per edge (low * V + high) sorts as the (low, high) rows would: the same
        # unique edges in the same order as np.unique(edges, axis=0), without its row-view copies.
        keys, inverse = np.unique(edges[:, 0] * len(vertices) + edges[:, 1], return_inverse=True)
        unique = np.stack(np.divmod(keys, len(vertices)), axis=1)
        del edges, keys
        midpoints = vertices[unique].mean(axis=1)
        midpoints /= np.linalg.norm(midpoints, axis=1, keepdims=True)
        middle = len(vertices) + inverse.reshape(3, -1).T  # per face: mid of (01, 12, 20)
        vertices = np.vstack((vertices, midpoints))
        a, b, c = faces.T
        ab, bc, ca = middle.T
        faces = np.concatenate(
            (
                np.stack((a, ab, ca), 1),
                np.stack((ab, b, bc), 1),
                np.stack((ca, bc, c), 1),
                np.stack((ab, bc, ca), 1),
            )
        )
    return vertices, faces


def lumps(
    directions: np.ndarray, rng: np.random.Generator, count: int, amplitude: float, width: float
) -> np.ndarray:
    """Relative radial displacement: a sum of smooth Gaussian bumps at random directions."""
    centers = rng.normal(size=(count, 3))
    centers /= np.linalg.norm(centers, axis=1, keepdims=True)
    heights = rng.uniform(-amplitude, amplitude, size=count)
    # In place: the (N, count) temporaries of the one-line expression were 4 x 52 MB at the
    # sinus's 163,842 vertices; the same operations in the same order, so the same bits.
    bumps = directions @ centers.T
    bumps -= 1.0
    bumps /= width**2
    np.exp(bumps, out=bumps)
    return bumps @ heights


def obj_file(mesh: TriangleMesh) -> Path:
    """The mesh as a Wavefront OBJ in the temp directory, written once per content."""
    digest = hashlib.sha256(mesh.vertices.tobytes() + mesh.triangles.tobytes()).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / f"vfteleop_mesh_{digest}.obj"
    if not path.exists():
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        mesh.write_obj(partial)
        partial.replace(path)  # atomic: a concurrent run never reads half a file
    return path


def load_into(
    world: World, mesh: TriangleMesh, position: tuple[float, float, float] = (0.0, 0.0, 0.0)
) -> int:
    """Add `mesh` as a static concave collision mesh at `position` (m); returns the PyBullet body id.

    Through an OBJ file: PyBullet's in-memory vertex arrays are capped far below 182,000
    triangles."""
    import pybullet  # here, not at the top: reading configs needs no physics (nor its banner)

    client = world.client
    shape = client.createCollisionShape(
        pybullet.GEOM_MESH, fileName=str(obj_file(mesh)), flags=pybullet.GEOM_FORCE_CONCAVE_TRIMESH
    )
    body = client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, basePosition=position)
    client.changeDynamics(body, -1, lateralFriction=world.params.friction)
    return body


@dataclass(frozen=True)
class PortParams:
    """An opening in a phantom's collision mesh where the tool enters (a nostril, a trocar):
    around the half-line from `point` along the unit `axis` (world frame, m), of `radius` (m)."""

    point: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius: float

    def __post_init__(self) -> None:
        if not self.radius > 0.0:
            raise SimError(f"phantom.port.radius: expected metres > 0, got {self.radius!r}")


def open_port(mesh: TriangleMesh, point: np.ndarray, axis: np.ndarray, radius: float) -> TriangleMesh:
    """`mesh` without the triangles that come within `radius` (m) of the half-line from `point`
    along the unit `axis` (the mesh's frame): the way in for a tool whose shaft and handle run
    along it. A triangle is cut when one of its vertices lies within the radius, or when the
    half-line passes through it; both tests are on the vertices' and centroid's distance to the
    line, so a radius above the triangles' size leaves no sliver in the opening."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    corners = mesh.vertices[mesh.triangles]  # (T, 3, 3)
    samples = np.concatenate((corners, corners.mean(axis=1, keepdims=True)), axis=1)
    offset = samples - np.asarray(point, dtype=float)
    along = offset @ axis
    across = np.linalg.norm(offset - along[..., None] * axis, axis=-1)
    cut = ((across < radius) & (along > 0.0)).any(axis=1)
    if not cut.any():
        raise SimError(f"phantom.port: no triangle within {radius} m of the port's axis: it opens nothing")
    return TriangleMesh(mesh.vertices, mesh.triangles[~cut].copy())


# The sinus as the physics collides with it: 20,480 triangles of the same surface (the
# icosphere's coarser levels are subsets of its vertices), within 18.5 um of the 327,680 the
# controller keeps the shaft 0.5 mm off (tests/test_phantom_collision.py); against the full mesh
# a step cost 1-6 ms of narrowphase, the shaft's box overlapping thousands of 0.15 mm triangles.
SINUS_COLLISION_SUBDIVISIONS = 5


# The sinus's fiducials (m, the cavity's frame): six bone screws around it, 28 mm from its centre
# (its half-extents: about 15, 10 and 21 mm), as a navigated sinus case places them on the skull
# around the nose; the skull phantom's pattern (four around, two over the top).
SINUS_FIDUCIALS = (
    0.028
    * np.array(
        [[1, 0, 0.3], [-1, 0, 0.3], [0, 1, 0.3], [0, -1, 0.3], [0.3, 0.3, 1], [-0.3, -0.3, 1]], dtype=float
    )
    / np.linalg.norm([1, 0, 0.3])
)


def sinus_cavity(seed: int = 0, size: float = 0.03, subdivisions: int = 7) -> TriangleMesh:
    """A closed, lumpy cavity about `size` m across; the triangles face INTO the cavity (the free
    space where the tool works), so their normals point away from the tissue walls. At the
    default 7 subdivisions: 327,680 triangles, over the seed's 182,000-triangle sinus model."""
    if subdivisions < 1:
        raise SimError("phantom.subdivisions: expected an integer >= 1")
    directions, faces = icosphere(subdivisions)
    rng = np.random.default_rng(seed)
    stretch = np.array([1.0, 0.7, 1.4])  # an elongated passage, not a ball
    radius = 1.0 + lumps(directions, rng, count=40, amplitude=0.25, width=0.35)
    vertices = 0.5 * size * directions * stretch * radius[:, None]
    return TriangleMesh(vertices, faces[:, ::-1].copy())


@dataclass(frozen=True)
class SkullPhantom:
    """Outer skull surface (outward triangles), a path wire embedded `wire_depth` under it
    (the 3-D curve the tool must trace, (N, 3)), and fiducials on the surface ((K, 3))."""

    mesh: TriangleMesh
    wire: np.ndarray
    fiducials: np.ndarray


def skull_phantom(
    seed: int = 0,
    semi_axes: tuple[float, float, float] = (0.09, 0.075, 0.065),
    wire_depth: float = 0.001,
    subdivisions: int = 5,
) -> SkullPhantom:
    directions, faces = icosphere(subdivisions)
    rng = np.random.default_rng(seed)
    axes = np.asarray(semi_axes, dtype=float)
    bumps = 1.0 + lumps(directions, rng, count=12, amplitude=0.03, width=0.5)
    mesh = TriangleMesh(directions * axes * bumps[:, None], faces)

    def surface(direction: np.ndarray) -> np.ndarray:
        unit = direction / np.linalg.norm(direction, axis=-1, keepdims=True)
        # Same lumps as the mesh, evaluated at these directions: regenerate them from the seed.
        radial = 1.0 + lumps(unit, np.random.default_rng(seed), count=12, amplitude=0.03, width=0.5)
        return unit * axes * radial[..., None]

    # The wire: a wavy arc over the crown, 60 degrees either side of the top.
    t = np.linspace(-1.0, 1.0, 400)
    polar = np.radians(60.0) * t
    azimuth = 0.4 * np.sin(3.0 * np.pi * t)
    direction = np.stack(
        (np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)), axis=1
    )
    on_surface = surface(direction)
    inward = on_surface / np.linalg.norm(on_surface, axis=1, keepdims=True)
    wire = on_surface - wire_depth * inward
    fiducial_directions = np.array(
        [[1, 0, 0.3], [-1, 0, 0.3], [0, 1, 0.3], [0, -1, 0.3], [0.3, 0.3, 1], [-0.3, -0.3, 1]], dtype=float
    )
    return SkullPhantom(mesh, wire, surface(fiducial_directions))
