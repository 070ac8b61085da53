"""Every shipped session's trace carries a 3D scene (docs/traces.md, "Scene"), read back here
with rerun's own reader: the static entities and their archetypes, and each time-varying
entity's archetype, its rows (one every SCENE_EVERY ticks) and its values against the scalar
channels of the same run (the tool's pose is tip/position and tip/rotation_xyzw, the arrow
the tissue force scaled, the flap runs from the front to the tip, the robot's joint transforms
chained through its URDF put the tool tip where tip/position says)."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from teleop.scene.decimate import MAX_TRIANGLES, decimate
from teleop.scene.moving import FORCE_SCALE, PEELED_POINTS, SCENE_EVERY, TRAIL_LENGTH
from teleop.scene.robot import multiply, quaternion_rpy, rotate
from teleop.scene.shapes import polyhedron
from teleop.session import load_session, run_session
from teleop.shipped import shipped

DURATION = 0.6  # s: three chunks, the last one partial
TICKS = 600
SESSIONS = ("membrane_peel", "sinus_forbidden_region", "skull_path_tracing", "surface_following")
COMMON_STATIC = {
    "/world": {"ViewCoordinates:xyz"},
    "/world/base": {"TransformAxes3D:axis_length"},
    "/world/tool": {"TransformAxes3D:axis_length"},
    "/world/tool/shaft": {"LineStrips3D:strips"},
}
STATIC = {
    "membrane_peel": {
        "/world/tissue/membrane/path": {"LineStrips3D:strips"},
        "/world/tissue/membrane/region": {"Mesh3D:vertex_positions", "Mesh3D:triangle_indices"},
    },
    "sinus_forbidden_region": {"/world/phantom/mesh": {"Mesh3D:vertex_positions", "Mesh3D:triangle_indices"}},
    "skull_path_tracing": {
        "/world/phantom/mesh": {"Mesh3D:vertex_positions", "Mesh3D:triangle_indices"},
        "/world/phantom/wire": {"LineStrips3D:strips"},
        "/world/phantom/fiducials": {"Points3D:positions"},
        "/world/constraints/wire": {"LineStrips3D:strips"},
    },
    "surface_following": {
        "/world/tissue/surface": {"Mesh3D:vertex_positions", "LineStrips3D:strips"},
        "/world/master/fixtures/slab": {"Mesh3D:vertex_positions", "LineStrips3D:strips"},
        "/world/master_pose": {"TransformAxes3D:axis_length"},
    },
}
POSE = {"Transform3D:translation", "Transform3D:quaternion"}
COMMON_MOVING = {"/world/tool": POSE, "/world/tip/trail": {"LineStrips3D:strips"}}
ARROW = {"/world/tissue/force": {"Arrows3D:origins", "Arrows3D:vectors", "Arrows3D:labels"}}
MOVING = {
    "membrane_peel": {
        **ARROW,
        "/world/tissue/membrane/flap": {"LineStrips3D:strips", "LineStrips3D:colors"},
        "/world/tissue/membrane/peeled": {"LineStrips3D:strips"},
    },
    "sinus_forbidden_region": {},
    "skull_path_tracing": {},
    "surface_following": {
        **ARROW,
        "/world/master_pose": {"Transform3D:translation", "Transform3D:mat3x3"},
        "/world/master": {"Transform3D:translation", "Transform3D:scale"},
    },
}
ROBOT = {"membrane_peel": "steady_hand", "surface_following": "iiwa_tool"}


class Scene:
    """A trace's entities: static components (entity -> component -> values) and time-varying
    rows (entity -> (ticks, component -> one list a row)), in tick order."""

    def __init__(self, path: Path) -> None:
        self.static: dict[str, dict[str, list]] = defaultdict(dict)
        self.static_rows: dict[str, dict[str, list]] = defaultdict(dict)  # a static chunk's every row
        parts: dict[str, list] = defaultdict(list)
        for chunk in RrdReader(path).stream():
            batch = chunk.to_record_batch()
            names = [n for n in batch.schema.names if ":" in n and not n.startswith("rerun.")]
            if chunk.is_static:
                for name in names:
                    self.static_rows[chunk.entity_path][name] = batch.column(name).to_pylist()
                    self.static[chunk.entity_path][name] = self.static_rows[chunk.entity_path][name][-1]
            elif "tick" in batch.schema.names:
                ticks = batch.column("tick").cast(pa.int64()).to_numpy()
                parts[chunk.entity_path].append((ticks, {n: batch.column(n).to_pylist() for n in names}))
        self.moving: dict[str, tuple[np.ndarray, dict[str, list]]] = {}
        for entity, pieces in parts.items():
            ticks = np.concatenate([t for t, _ in pieces])
            order = np.argsort(ticks, kind="stable")
            columns = {name: [v for _, p in pieces for v in p[name]] for name in pieces[0][1]}
            self.moving[entity] = (ticks[order], {n: [v[i] for i in order] for n, v in columns.items()})

    def rows(self, entity: str, component: str) -> np.ndarray:
        """One value a row (each row holds one instance)."""
        values = self.moving[entity][1][component]
        assert all(len(v) == 1 for v in values), (entity, component)
        return np.array([v[0] for v in values], dtype=object if isinstance(values[0][0], str) else float)


@pytest.fixture(scope="module", params=SESSIONS)
def run(request, tmp_path_factory):
    name = request.param
    record: dict[str, np.ndarray] = {}
    path = tmp_path_factory.mktemp(name) / f"{name}.rrd"
    run_session(load_session(shipped()[name]), path, duration=DURATION, record=record)
    return name, Scene(path), record


SCENE_TICKS = np.arange(0, TICKS, SCENE_EVERY)


def test_the_static_entities_and_their_archetypes(run) -> None:
    name, scene, _ = run
    for entity, components in {**COMMON_STATIC, **STATIC[name]}.items():
        assert components <= set(scene.static[entity]), entity
    robot = ROBOT.get(name, "steady_hand")
    assert "CoordinateFrame:frame" in scene.static[f"/world/{robot}"]
    link = f"/world/{robot}/base_in_world"
    assert scene.static[link]["Transform3D:parent_frame"] == ["tf#/world"]  # the URDF tied to the world
    assert any("/visual_geometries/" in entity for entity in scene.static)
    assert not any("/collision_geometries/" in entity for entity in scene.static)


def test_every_moving_entity_has_a_row_every_scene_tick(run) -> None:
    name, scene, _ = run
    for entity, components in {**COMMON_MOVING, **MOVING[name]}.items():
        ticks, columns = scene.moving[entity]
        np.testing.assert_array_equal(ticks, SCENE_TICKS, err_msg=entity)  # 100 Hz: ticks / 10 rows
        assert components <= set(columns), entity


def test_the_tool_pose_is_the_recorded_tip_pose(run) -> None:
    _, scene, record = run
    translation = scene.rows("/world/tool", "Transform3D:translation")
    quaternion = scene.rows("/world/tool", "Transform3D:quaternion")
    # float32 in the file: a micrometre at most at these distances
    np.testing.assert_allclose(translation, record["tip/position"][SCENE_TICKS], rtol=0, atol=1e-7)
    np.testing.assert_allclose(quaternion, record["tip/rotation_xyzw"][SCENE_TICKS], rtol=0, atol=1e-7)


def test_the_trail_holds_the_last_tip_positions(run) -> None:
    _, scene, record = run
    strips = scene.moving["/world/tip/trail"][1]["LineStrips3D:strips"]
    tips = record["tip/position"][SCENE_TICKS]
    for i, (strip,) in enumerate(strips):
        expected = tips[max(0, i + 1 - TRAIL_LENGTH) : i + 1]
        np.testing.assert_allclose(np.array(strip), expected, rtol=0, atol=1e-7)


def test_the_force_arrow_is_the_tissue_force_scaled_and_labelled(run) -> None:
    name, scene, record = run
    if "/world/tissue/force" not in MOVING[name]:
        assert "/world/tissue/force" not in scene.moving
        return
    force = record["tissue/force"][SCENE_TICKS]
    origins = scene.rows("/world/tissue/force", "Arrows3D:origins")
    vectors = scene.rows("/world/tissue/force", "Arrows3D:vectors")
    labels = scene.rows("/world/tissue/force", "Arrows3D:labels")
    np.testing.assert_allclose(origins, record["tip/position"][SCENE_TICKS], rtol=0, atol=1e-7)
    np.testing.assert_allclose(vectors, FORCE_SCALE * force, rtol=1e-6, atol=1e-12)
    assert list(labels) == [f"{1e3 * n:.2f} mN" for n in np.linalg.norm(force, axis=1)]


def test_the_flap_runs_from_the_front_to_the_tip(run) -> None:
    name, scene, record = run
    if name != "membrane_peel":
        return
    spec = load_session(shipped()[name]).sim.tissue
    start, direction = spec.path.start, spec.path.direction
    peeled = record["tissue/peel"][SCENE_TICKS, 0]
    fronts = start + peeled[:, None] * direction
    flaps = [
        np.array(strip) for (strip,) in scene.moving["/world/tissue/membrane/flap"][1]["LineStrips3D:strips"]
    ]
    np.testing.assert_allclose([f[0] for f in flaps], fronts, rtol=0, atol=1e-7)
    np.testing.assert_allclose([f[1] for f in flaps], record["tip/position"][SCENE_TICKS], rtol=0, atol=1e-7)
    tracks = scene.moving["/world/tissue/membrane/peeled"][1]["LineStrips3D:strips"]
    for (track,), front in zip(tracks, fronts, strict=True):
        track = np.array(track)
        assert track.shape == (PEELED_POINTS, 3)
        np.testing.assert_allclose(track[[0, -1]], [start, front], rtol=0, atol=1e-7)


def test_the_joint_transforms_put_the_tool_tip_at_the_recorded_tip(run) -> None:
    """The URDF's static joint transforms, the movable ones replaced by the trace's at each
    scene tick, chained from the base to `tool_tip`: the tip where tip/position has it (joint
    positions are read after the tick's physics, the tip before: a tick's motion apart)."""
    name, scene, record = run
    robot = ROBOT.get(name, "steady_hand")
    static = scene.static_rows["/world/urdf_static"]
    ticks, columns = scene.moving[f"/world/{robot}/joints"]
    dof = len(set(np.array(columns["Transform3D:child_frame"], dtype=object)[:, 0]))
    np.testing.assert_array_equal(ticks, np.repeat(SCENE_TICKS, dof))  # a row a joint a scene tick
    parent_of = {c: (p, t, q) for p, c, t, q in _transforms(static)}
    moving = list(_transforms(columns))
    tips = record["tip/position"][SCENE_TICKS]
    for row, tip in enumerate(tips):
        joints = {c: (p, t, q) for p, c, t, q in moving[row * dof : (row + 1) * dof]}
        position, frame = np.zeros(3), "tool_tip"
        while frame in parent_of:  # up the chain: x_parent = R x_child + t
            parent, t, q = joints.get(frame, parent_of[frame])
            position = rotate(np.array([q]), np.array([position]))[0] + t
            frame = parent
        np.testing.assert_allclose(position, tip, rtol=0, atol=2e-5)


def _transforms(columns: dict):
    for parent, child, t, q in zip(
        columns["Transform3D:parent_frame"],
        columns["Transform3D:child_frame"],
        columns["Transform3D:translation"],
        columns["Transform3D:quaternion"],
        strict=True,
    ):
        yield parent[0], child[0], np.array(t[0]), np.array(q[0])


def test_the_master_pose_is_the_desired_slave_pose(run) -> None:
    name, scene, record = run
    if name != "surface_following":
        return
    translation = scene.rows("/world/master_pose", "Transform3D:translation")
    np.testing.assert_allclose(translation, record["slave/desired_position"][SCENE_TICKS], rtol=0, atol=1e-7)
    rotations = scene.rows("/world/master_pose", "Transform3D:mat3x3")
    for matrix in rotations:  # a rotation, whatever its storage order
        matrix = np.reshape(matrix, (3, 3))
        np.testing.assert_allclose(matrix @ matrix.T, np.eye(3), atol=1e-6)
    scale = scene.rows("/world/master", "Transform3D:scale")
    np.testing.assert_allclose(scale, 0.2, rtol=1e-6)  # the mapping's motion scale


def test_the_phantom_mesh_is_capped(run) -> None:
    name, scene, _ = run
    if "/world/phantom/mesh" not in scene.static:
        return
    triangles = scene.static["/world/phantom/mesh"]["Mesh3D:triangle_indices"]
    full = {"sinus_forbidden_region": 327_680, "skull_path_tracing": 20_480}[name]
    assert len(triangles) == min(full, len(triangles)) <= MAX_TRIANGLES
    assert (len(triangles) < full) == (full > MAX_TRIANGLES)  # the sinus cut, the skull whole


def test_decimation_keeps_the_shape_within_a_cell() -> None:
    from sims.phantoms import icosphere

    vertices, triangles = icosphere(6)  # 81,920 triangles of the unit sphere
    kept_vertices, kept = decimate(vertices, triangles, 5000)
    assert 2500 < len(kept) <= 5000
    cell = np.sqrt(2 * 4 * np.pi / 5000)  # the first cell size for the sphere's area
    radius = np.linalg.norm(kept_vertices, axis=1)
    assert radius.max() <= 1.0 + 1e-12 and radius.min() > 1.0 - 2 * cell  # merged means: inside
    assert decimate(vertices[:12], triangles[:10], 5000)[1].shape == (10, 3)  # under the cap: as is


def test_the_polyhedron_of_half_spaces() -> None:
    normals = np.vstack((np.eye(3), -np.eye(3)))
    faces = polyhedron(normals, np.ones(6))  # the cube |x|, |y|, |z| <= 1
    assert len(faces) == 6
    for face, normal in zip(faces, normals, strict=True):
        assert face.shape == (4, 3)
        np.testing.assert_allclose(face @ normal, 1.0)
        np.testing.assert_allclose(np.abs(face), 1.0)
        edges = np.linalg.norm(np.roll(face, -1, axis=0) - face, axis=1)
        np.testing.assert_allclose(edges, 2.0)  # in order around the face: no diagonals


def test_the_urdf_rpy_quaternion() -> None:
    """URDF's rpy is R = Rz(yaw) Ry(pitch) Rx(roll): a quarter turn of roll then of yaw takes y
    to z and then keeps it; x goes to y."""
    q = quaternion_rpy(np.pi / 2, 0.0, np.pi / 2)[None]
    np.testing.assert_allclose(rotate(q, np.array([[0.0, 1.0, 0.0]]))[0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(rotate(q, np.array([[1.0, 0.0, 0.0]]))[0], [0, 1, 0], atol=1e-12)
    identity = multiply(q, q * np.array([-1, -1, -1, 1]))[0]
    np.testing.assert_allclose(identity, [0, 0, 0, 1], atol=1e-12)


def test_a_sphere_constraint_is_drawn_as_its_polyhedron() -> None:
    from teleop.controller.constraints import StayWithinSphere
    from teleop.scene.static import constraint_items

    sphere = StayWithinSphere("ball", np.array([0.0, 0.0, 0.1]), 0.01)  # 4 x 4 + 2 faces
    ((entity, (mesh, outline)),) = constraint_items([sphere], None)
    assert entity == "world/constraints/ball"
    corners = np.array(mesh.vertex_positions.as_arrow_array().to_pylist())
    reach = (corners - [0.0, 0.0, 0.1]) @ sphere.directions.T
    assert reach.max() <= 0.01 + 1e-7  # within every face's half-space (float32 corners)
    assert np.linalg.norm(corners - [0.0, 0.0, 0.1], axis=1).min() >= 0.01 - 1e-7  # circumscribed
    assert len(outline.strips.as_arrow_array()) == len(sphere.directions)  # a face a direction
