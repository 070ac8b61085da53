"""`anatomy/clearance`: the tool's clearance to the TRUE anatomy, every tick (seed slides 49-58;
docs/study_sinus_boundary.md). The controller's own `controller/clearance` is against the mesh it
knows (registered, with error: docs/registration.md) and from its shaft's sample points; this one
is what the anatomy itself sees: the tool's shaft (a capsule of its real radius and length) and
tip bead (sims/urdf.py) against the true cavity mesh, with coal (`core.tool_clearance`),
negative when the tool is past the wall.

Only the sinus phantom (the cavity the tool works inside) has it. The mesh is the full-resolution
one (327,680 triangles), opened at the phantom's port as the physics' copy is (the shaft's way in:
no anatomy there), and the walk past the wall stops at the port's point (above it, the shaft is out
of the cavity). The opened mesh and its BVH (about 1 s to build) are kept for the process's next
session of the same phantom (a study's trials).
"""

from __future__ import annotations

import functools

import numpy as np

from core.mesh import TriangleMesh
from core.tool_clearance import ToolClearance
from sims.config import SimConfig
from sims.phantoms import open_port


def anatomy_clearance(sim: SimConfig, geometry: dict[str, np.ndarray] | None) -> ToolClearance | None:
    """The true cavity's clearance gauge of a sinus session (None for any other phantom, or none).
    `geometry`: the true phantom in world coordinates (`SimConfig.phantom_geometry`)."""
    phantom = sim.phantom
    if phantom is None or phantom.kind != "sinus" or geometry is None:
        return None
    port = phantom.port
    opening = None if port is None else (port.point, port.axis, port.radius)
    vertices = np.ascontiguousarray(geometry["vertices"], dtype=float).tobytes()
    triangles = np.ascontiguousarray(geometry["triangles"], dtype=np.int64).tobytes()
    mesh = _true_mesh(vertices, triangles, opening)
    cut = None if port is None else (np.asarray(port.point), np.asarray(port.axis))
    tool = sim.tool
    return ToolClearance(mesh, tool.shaft_length, tool.shaft_diameter / 2, tool.bead_radius, cut=cut)


@functools.lru_cache(maxsize=2)
def _true_mesh(vertices: bytes, triangles: bytes, opening: tuple | None) -> TriangleMesh:
    """A mesh (its arrays' bytes: the cache's key), opened at the port (point, axis, radius;
    None: closed), its BVH and vertex -> triangle map built: the true one and the controller's
    (registered) one of a study's trials. Shared only read-only: the queries' state is their
    own (`MeshQuery`)."""
    corners = np.frombuffer(triangles, dtype=np.int64).reshape(-1, 3)
    mesh = TriangleMesh(np.frombuffer(vertices).reshape(-1, 3), corners)
    if opening is not None:
        point, axis, radius = opening
        mesh = open_port(mesh, np.asarray(point), np.asarray(axis), radius)
    mesh.bvh  # noqa: B018 (built once here, not in the first tick)
    mesh.one_ring(0)  # its vertex -> triangle map (0.2 s at 327,680 triangles)
    return mesh


def controller_phantom(sim: SimConfig, known: dict[str, np.ndarray] | None) -> dict[str, np.ndarray] | None:
    """The phantom as the controller's constraints take it: `known` (the true or registered
        geometry, world frame), opened at the phantom's port as the physics' copy and the true mesh
        are (the shaft's way in), with the port's plane as `cut` (point, axis: above it the shaft is
        out of the anatomy, and a boundary puts no row there) and the opened `mesh` (its BVH built:
        kept for the process's next session of the same geometry, as `_true_mesh`). A closed model
        would read the shaft in the opening as behind the roof; `port_radius`, the hole's radius (its rim
    above the cut: cylinder rows). Unchanged without a port."""
    port = None if sim.phantom is None else sim.phantom.port
    if known is None or port is None or "triangles" not in known:
        return known
    point, axis = np.asarray(port.point, dtype=float), np.asarray(port.axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    vertices = np.ascontiguousarray(known["vertices"], dtype=float).tobytes()
    triangles = np.ascontiguousarray(known["triangles"], dtype=np.int64).tobytes()
    opened = _true_mesh(vertices, triangles, (tuple(point.tolist()), tuple(axis.tolist()), port.radius))
    # port_radius: the hole's cylinder, whose band above the cut gets cylinder rows (MeshBoundary)
    cut = {"cut": (point, axis), "port_radius": float(port.radius)}
    return {**known, "triangles": opened.triangles, **cut, "mesh": opened}


def tool_axis(quaternion: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """The tool's z axis (along the shaft, toward the tip) in the world, from the tip's rotation
    (x, y, z, w): the third column of its matrix."""
    x, y, z, w = quaternion
    return 2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)
