"""The scene's static part, built once as a session is set up: the phantom, the tissue, the
geometry of the controller's constraints and of teleoperation's master-side fixtures, the
robot's base frame, and the tool's shaft in the tool's frame. Each item is an entity path under
`world/` and the rerun archetypes logged there (docs/traces.md, "Scene")."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np
import rerun as rr

from teleop.scene import shapes
from teleop.scene.decimate import decimate

Item = tuple[str, tuple]  # entity path, archetypes

PLANE_HALF = 0.02  # m: a plane (a slab, a fixture, a boundary) is drawn as a 40 mm square
LINE_HALF = 0.02  # m: a line, either side of its point
MEMBRANE_LENGTH = 0.03  # m of a line path drawn ahead of the front
BASE_AXES = 0.05  # m: the robot's base frame
TOOL_AXES = 0.005  # m: the tool's frame at the tip
PHANTOM = (215, 200, 170, 140)  # bone, translucent: the tool inside stays visible
TISSUE = (230, 120, 120, 110)
CONSTRAINT = (255, 170, 0, 90)
CONSTRAINT_LINE = (255, 170, 0)
PATH = (60, 200, 90)
MASTER = (90, 140, 255, 90)


def mesh(vertices: np.ndarray, triangles: np.ndarray, color) -> rr.Mesh3D:
    return rr.Mesh3D(
        vertex_positions=np.asarray(vertices, dtype=np.float32),
        triangle_indices=np.asarray(triangles, dtype=np.uint32),
        albedo_factor=color,
    )


def strips(lines: Iterable[np.ndarray], color, radius: float | None = None, labels=None) -> rr.LineStrips3D:
    lines = [np.asarray(line, dtype=np.float32) for line in lines]
    return rr.LineStrips3D(lines, colors=color, radii=radius, labels=labels)


def phantom_items(geometry: dict[str, np.ndarray] | None) -> list[Item]:
    """The phantom's mesh (capped at `decimate.MAX_TRIANGLES`), the skull's wire and fiducials."""
    if geometry is None:
        return []
    vertices, triangles = decimate(geometry["vertices"], geometry["triangles"])
    items: list[Item] = [("world/phantom/mesh", (mesh(vertices, triangles, PHANTOM),))]
    if "wire" in geometry:
        items.append(("world/phantom/wire", (strips([geometry["wire"]], PATH, 0.0002),)))
    if "fiducials" in geometry:
        items.append(("world/phantom/fiducials", (rr.Points3D(geometry["fiducials"], radii=0.001),)))
    return items


def tissue_entity(name: str | None, part: str) -> str:
    """A tissue's scene entity: `world/tissue/<part>`, or `world/tissue/<name>/<part>` named."""
    return f"world/tissue/{part}" if name is None else f"world/tissue/{name}/{part}"


def tissue_items(spec) -> list[Item]:
    """A slab's surface patch, a sphere, or a membrane's path and region and its substrate's
    patch (`sims.config` specs), under the entry's name if it has one."""
    from sims.config import MembraneSpec, SlabSpec, SphereSpec

    name = spec.name
    if isinstance(spec, SlabSpec):
        return [(tissue_entity(name, "surface"), _plane(spec.point, spec.normal))]
    if isinstance(spec, SphereSpec):
        sphere = rr.Ellipsoids3D(centers=[spec.center], half_sizes=[[spec.radius] * 3], colors=[TISSUE])
        return [(tissue_entity(name, "surface"), (sphere,))]
    if isinstance(spec, MembraneSpec):
        items = membrane_items(spec)
        if spec.substrate is not None:
            items.append((tissue_entity(name, "substrate"), _plane(spec.path.start, spec.substrate.normal)))
        return items
    return []


def _plane(point: np.ndarray, normal: np.ndarray) -> tuple:
    corners, triangles = shapes.plane_patch(point, normal, PLANE_HALF)
    return (mesh(corners, triangles, TISSUE), strips([shapes.closed(corners)], TISSUE))


def membrane_items(spec) -> list[Item]:
    """The front's path (a line 30 mm ahead, or its circle) and the membrane's region: the
    strip of its width along that path, on the substrate (the path's plane, z up)."""
    path, width = spec.path, spec.params.width
    if path.center is None:
        line = np.array([path.start, path.start + MEMBRANE_LENGTH * path.direction])
        across = np.cross([0.0, 0.0, 1.0], path.direction)
        across = across / np.linalg.norm(across) if np.linalg.norm(across) > 0 else np.array([0.0, 1.0, 0.0])
        half = 0.5 * width * across
        corners = np.array([line[0] - half, line[1] - half, line[1] + half, line[0] + half])
        region = mesh(corners, [[0, 1, 2], [0, 2, 3]], TISSUE)
    else:
        line = shapes.circle(path.center, [0.0, 0.0, 1.0], path.radius)
        inner = shapes.circle(path.center, [0.0, 0.0, 1.0], max(path.radius - width / 2, 0.0))
        outer = shapes.circle(path.center, [0.0, 0.0, 1.0], path.radius + width / 2)
        count = len(line) - 1
        triangles = [[i, i + 1, count + 1 + i] for i in range(count)]
        triangles += [[i + 1, count + 2 + i, count + 1 + i] for i in range(count)]
        region = mesh(np.vstack((inner, outer)), triangles, TISSUE)
    where = tissue_entity(spec.name, "membrane")
    return [
        (f"{where}/path", (strips([line], PATH, 0.0001),)),
        (f"{where}/region", (region,)),
    ]


def constraint_items(constraints: Iterable, phantom: dict[str, np.ndarray] | None) -> list[Item]:
    """Each constraint's geometry under `world/constraints/<name>`; kinds without any (tip
    direction, rotation about an axis) draw nothing, nor a mesh boundary on the phantom drawn."""
    items: list[Item] = []
    for constraint in constraints:
        archetypes = tuple(_constraint(constraint, phantom))
        if archetypes:
            items.append((f"world/constraints/{constraint.name}", archetypes))
    return items


def _constraint(constraint, phantom) -> Iterator:
    from teleop.controller import constraints as c

    if isinstance(constraint, c.BoundaryPlanes | c.StayOnPlane):
        points = np.atleast_2d(
            constraint.point if isinstance(constraint, c.StayOnPlane) else constraint.points
        )
        normals = np.atleast_2d(
            constraint.normal if isinstance(constraint, c.StayOnPlane) else constraint.normals
        )
        yield from _planes(points, normals, CONSTRAINT)
    elif isinstance(constraint, c.StayWithinSphere) and len(constraint.directions) > shapes.MAX_FACES:
        yield rr.Ellipsoids3D(centers=[constraint.center], half_sizes=[[constraint.radius] * 3])
    elif isinstance(constraint, c.StayWithinSphere):
        offsets = constraint.directions @ np.asarray(constraint.center, dtype=float) + constraint.radius
        faces = shapes.polyhedron(constraint.directions, offsets)
        yield mesh(*shapes.fan(faces), CONSTRAINT)
        yield strips([shapes.closed(face) for face in faces], CONSTRAINT_LINE)
    elif isinstance(constraint, c.StayOnPoint):
        yield rr.Points3D([constraint.point], radii=0.0005, colors=[CONSTRAINT_LINE])
    elif isinstance(constraint, c.MoveAlongLine):
        yield strips([shapes.segment(constraint.point, constraint.direction, LINE_HALF)], CONSTRAINT_LINE)
    elif isinstance(constraint, c.MoveAlongCurve):
        yield strips([constraint.path()], CONSTRAINT_LINE, 0.0001)
    elif isinstance(constraint, c.RemoteCenterOfMotion):
        yield rr.Points3D(
            [constraint.port], radii=max(constraint.tolerance, 0.0005), colors=[CONSTRAINT_LINE]
        )
    elif isinstance(constraint, c.MeshBoundary) and not _same_mesh(constraint.mesh, phantom):
        yield mesh(*decimate(constraint.mesh.vertices, constraint.mesh.triangles), CONSTRAINT)
    elif isinstance(constraint, c.SlaveCollision):
        yield rr.Points3D(constraint.other_points, radii=constraint.safe_distance, colors=[CONSTRAINT_LINE])


def _planes(points: np.ndarray, normals: np.ndarray, color) -> Iterator:
    patches = [shapes.plane_patch(p, n, PLANE_HALF) for p, n in zip(points, normals, strict=True)]
    vertices = np.vstack([corners for corners, _ in patches])
    triangles = np.vstack([triangles + 4 * i for i, (_, triangles) in enumerate(patches)])
    yield mesh(vertices, triangles, color)
    yield strips([shapes.closed(corners) for corners, _ in patches], color[:3])


def _same_mesh(mesh_, phantom) -> bool:
    return (
        phantom is not None
        and mesh_.triangles.shape == phantom["triangles"].shape
        and np.array_equal(mesh_.vertices, phantom["vertices"])
    )


def fixture_items(fixtures: Iterable, root: str = "world/master/fixtures") -> list[Item]:
    """Master-side fixtures, in the master's frame (`world/master` maps it into the world): a
    surface fixture's plane, sphere or mesh; any other kind, the origin of its position frame."""
    from compliance.mesh import MeshSurface
    from compliance.surface_fixture import SurfaceFixture
    from compliance.surfaces import Plane, Sphere

    items: list[Item] = []
    for fixture in fixtures:
        surface = getattr(fixture, "surface", None) if isinstance(fixture, SurfaceFixture) else None
        if isinstance(surface, Plane):
            archetypes = tuple(_planes(surface.point[None], surface.normal[None], MASTER))
        elif isinstance(surface, Sphere):
            sphere = rr.Ellipsoids3D(
                centers=[surface.center], half_sizes=[[surface.radius] * 3], colors=[MASTER]
            )
            archetypes = (sphere,)
        elif isinstance(surface, MeshSurface):
            archetypes = (mesh(*decimate(surface.mesh.vertices, surface.mesh.triangles), MASTER),)
        elif hasattr(fixture, "world_p_position"):
            archetypes = (rr.Points3D([fixture.world_p_position], radii=0.0005, colors=[MASTER[:3]]),)
        else:
            continue
        items.append((f"{root}/{fixture.name}", archetypes))
    return items


def frame_items(shaft_length: float) -> list[Item]:
    """The world's axes (z up), the robot's base frame (the world's origin: the robots are
    loaded there) and the tool: its axes at the tip and its shaft, in the tool's frame (z
    along the shaft toward the tip), which `world/tool`'s pose moves."""
    return [
        ("world", (rr.ViewCoordinates.RIGHT_HAND_Z_UP,)),
        ("world/base", (rr.TransformAxes3D(axis_length=BASE_AXES),)),
        ("world/tool", (rr.TransformAxes3D(axis_length=TOOL_AXES),)),
        (
            "world/tool/shaft",
            (strips([[[0.0, 0.0, -shaft_length], [0.0, 0.0, 0.0]]], (200, 200, 210), 0.00045),),
        ),
    ]
