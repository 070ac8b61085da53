"""core.mesh: the triangle mesh, its files and its BVH queries, against brute force in numpy."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import compliance
from compliance import ConfigError
from core.mesh import MeshError, MeshQuery, TriangleMesh

# The unit octahedron, outward winding: 8 faces, inradius 1/sqrt(3).
OCTAHEDRON = TriangleMesh(
    np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float),
    np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]),
)


def closest_on_triangles(p: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Brute force for (T, 3, 3) triangles: the projection onto each plane where it falls inside,
    else the nearest of the three edges' clamped projections. (T, 3) closest points."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    n = np.cross(b - a, c - a)
    on_plane = p - (np.einsum("ij,ij->i", p - a, n) / np.einsum("ij,ij->i", n, n))[:, None] * n
    inside = np.ones(len(a), dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(v - u, on_plane - u), n) >= 0.0
    candidates = [np.where(inside[:, None], on_plane, np.inf)]
    for u, v in ((a, b), (b, c), (c, a)):
        t = np.clip(np.einsum("ij,ij->i", p - u, v - u) / np.einsum("ij,ij->i", v - u, v - u), 0.0, 1.0)
        candidates.append(u + t[:, None] * (v - u))
    stacked = np.stack(candidates, axis=1)  # (T, 4, 3)
    distances = np.linalg.norm(np.nan_to_num(stacked - p, nan=np.inf, posinf=np.inf), axis=2)
    return stacked[np.arange(len(a)), np.argmin(distances, axis=1)]


def random_mesh(seed: int, count: int, size: float = 0.02) -> TriangleMesh:
    """A soup of `count` random triangles about `size` m across, well away from zero area."""
    rng = np.random.default_rng(seed)
    vertices = rng.normal(size=(3 * count, 3)) * size
    triangles = np.arange(3 * count).reshape(count, 3)
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    keep = area > 1e-3 * size**2
    keep[0] = True
    vertices[triangles[0]] = [[0, 0, 0], [size, 0, 0], [0, size, 0]]
    return TriangleMesh(vertices, triangles[keep])


meshes = st.builds(random_mesh, st.integers(0, 2**32 - 1), st.integers(1, 25))
points = st.tuples(*[st.floats(-0.04, 0.04)] * 3).map(np.array)


@settings(max_examples=80)
@given(mesh=meshes, point=points)
def test_closest_point_matches_brute_force(mesh: TriangleMesh, point: np.ndarray) -> None:
    nearest, triangle = MeshQuery(mesh).closest_triangle(point)
    reference = closest_on_triangles(point, mesh.vertices[mesh.triangles])
    distances = np.linalg.norm(reference - point, axis=1)
    np.testing.assert_allclose(np.linalg.norm(point - nearest), distances.min(), atol=1e-10)
    # The triangle reported holds the closest point.
    on_triangle = closest_on_triangles(nearest, mesh.vertices[mesh.triangles[[triangle]]])[0]
    np.testing.assert_allclose(on_triangle, nearest, atol=1e-10)


@settings(max_examples=40)
@given(
    mesh=meshes,
    start=points,
    steps=st.lists(points, min_size=1, max_size=30),
    scale=st.sampled_from([1e-3, 0.05, 1.0]),
)
def test_tracking_queries_equal_cold_queries(mesh, start, steps, scale) -> None:
    # Consecutive queries seed coal with the previous answer as a bound; any walk, small steps
    # or jumps, must give the unbounded answer (the controller caches these distances).
    tracking, cold = MeshQuery(mesh), MeshQuery(mesh)
    point = start
    for step in steps:
        point = point + step * scale
        nearest, _ = tracking.closest_triangle(point)
        cold.forget()
        expected, _ = cold.closest_triangle(point)
        np.testing.assert_allclose(
            np.linalg.norm(point - nearest), np.linalg.norm(point - expected), atol=1e-12
        )


def test_batched_queries_equal_single_ones() -> None:
    mesh = random_mesh(3, 20)
    query_points = np.random.default_rng(4).normal(size=(15, 3)) * 0.03
    nearest, triangles = MeshQuery(mesh).closest_triangles(query_points)
    single = MeshQuery(mesh)
    for i, point in enumerate(query_points):
        expected, triangle = single.closest_triangle(point)
        np.testing.assert_array_equal(nearest[i], expected)
        assert triangles[i] == triangle


@pytest.mark.parametrize("depth", [1e-4, 0.01, 0.1])
def test_signed_distance_is_positive_where_the_triangles_face(depth: float) -> None:
    # Over a face's centroid, within the inradius, the face itself is the closest feature.
    inward = TriangleMesh(OCTAHEDRON.vertices, OCTAHEDRON.triangles[:, ::-1])
    query, flipped = MeshQuery(OCTAHEDRON), MeshQuery(inward)
    for face in range(8):
        centroid = OCTAHEDRON.vertices[OCTAHEDRON.triangles[face]].mean(axis=0)
        outward = centroid / np.linalg.norm(centroid)
        np.testing.assert_allclose(OCTAHEDRON.face_normals[face], outward, atol=1e-15)
        for side in (1.0, -1.0):
            point = centroid + side * depth * outward
            assert query.signed_distance(point) == pytest.approx(side * depth, abs=1e-12)
            assert flipped.signed_distance(point) == pytest.approx(-side * depth, abs=1e-12)


def test_face_offsets_and_one_ring_against_brute_force() -> None:
    mesh = OCTAHEDRON
    for t, corners in enumerate(mesh.triangles):
        np.testing.assert_allclose(mesh.face_normals[t] @ mesh.vertices[corners].T, mesh.face_offsets[t])
        sharing = np.flatnonzero(np.isin(mesh.triangles, corners).any(axis=1))
        np.testing.assert_array_equal(mesh.one_ring(t), sharing)
    assert len(mesh.one_ring(0)) == 7  # on the octahedron only the opposite face shares no vertex
    assert mesh.face_offsets[0] == pytest.approx(1 / np.sqrt(3))


def test_face_normals_equal_the_plain_formula_bit_for_bit() -> None:
    # Computed in place to spare (T, 3) temporaries on big meshes: the same bits as written plainly.
    mesh = random_mesh(seed=5, count=400)
    a, b, c = (mesh.vertices[mesh.triangles[:, i]] for i in range(3))
    normals = np.cross(b - a, c - a)
    np.testing.assert_array_equal(mesh.face_normals, normals / np.linalg.norm(normals, axis=1)[:, None])
    assert not mesh.vertices.flags.writeable and not mesh.face_normals.flags.writeable


def test_arrays_are_read_only_and_the_bvh_is_shared() -> None:
    with pytest.raises(ValueError, match="read-only"):
        OCTAHEDRON.vertices[0, 0] = 2.0
    assert MeshQuery(OCTAHEDRON)._bvh is MeshQuery(OCTAHEDRON)._bvh


@pytest.mark.parametrize(
    ("vertices", "triangles", "match"),
    [
        ([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]], "degenerate"),
        (np.eye(3), [[0, 1, 3]], "indices"),
        (np.eye(3), [[0, 1, -1]], "indices"),
        (np.eye(3), [[0, 1, 1.5]], "integer"),
        (np.eye(3)[:2], [[0, 1, 0]], "V >= 3"),
        ([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]], [[0, 1, 2]], "finite"),
        ([["a", "b", "c"]] * 3, [[0, 1, 2]], "real numbers"),
        (np.eye(3), np.zeros((0, 3), dtype=int), "T >= 1"),
    ],
)
def test_invalid_arrays_are_rejected(vertices, triangles, match: str) -> None:
    with pytest.raises(MeshError, match=match):
        TriangleMesh(np.asarray(vertices), np.asarray(triangles))


def test_whole_float_indices_are_indices() -> None:
    mesh = TriangleMesh(np.eye(3), np.array([[0.0, 1.0, 2.0]]))
    assert mesh.triangles.dtype == np.int64


def test_obj_written_in_blocks_is_the_whole_mesh(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Blocks of 4 rows over 21 vertices and 7 triangles: partial last blocks on both sections.
    import core.mesh

    monkeypatch.setattr(core.mesh, "_OBJ_BLOCK", 4)
    mesh = random_mesh(3, 7)
    assert len(mesh.vertices) % 4 and len(mesh.triangles) % 4
    mesh.write_obj(tmp_path / "blocks.obj")
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in mesh.vertices.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.triangles.tolist()]
    assert (tmp_path / "blocks.obj").read_text() == "\n".join(lines) + "\n"


def test_obj_round_trip_and_polygons(tmp_path: Path) -> None:
    mesh = random_mesh(5, 12)
    mesh.write_obj(tmp_path / "soup.obj")
    again = TriangleMesh.load(tmp_path / "soup.obj")
    np.testing.assert_array_equal(again.triangles, mesh.triangles)
    np.testing.assert_allclose(again.vertices, mesh.vertices, rtol=1e-8)
    # A quad with texture/normal indices, given once counted forward and once backward: fanned.
    quad = "# a unit square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
    for face in ("f 1/1/1 2/2/1 3/3/1 4//1", "f -4 -3 -2 -1"):
        (tmp_path / "quad.obj").write_text(quad + face + "\n")
        square = TriangleMesh.load(tmp_path / "quad.obj")
        np.testing.assert_array_equal(square.triangles, [[0, 1, 2], [0, 2, 3]])
        np.testing.assert_allclose(square.face_normals, [[0, 0, 1], [0, 0, 1]])


def test_npz_round_trip(tmp_path: Path) -> None:
    np.savez(tmp_path / "octahedron.npz", vertices=OCTAHEDRON.vertices, triangles=OCTAHEDRON.triangles)
    again = TriangleMesh.load(tmp_path / "octahedron.npz")
    np.testing.assert_array_equal(again.vertices, OCTAHEDRON.vertices)
    np.testing.assert_array_equal(again.triangles, OCTAHEDRON.triangles)


SECRET = "hunter2-do-not-echo"


def write_binary_obj(path: Path) -> None:
    path.write_bytes(b"v 0 0 0\n" + SECRET.encode() + b"\xff\xfe\x00\x81" + bytes(range(256)))


def write_bad_obj_line(path: Path) -> None:
    path.write_text(f"v 0 0 0\nv 1 0 0\nv {SECRET} 1 0\nf 1 2 3\n")


def write_bad_obj_face(path: Path) -> None:
    path.write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {SECRET}\n")


def write_zero_obj_index(path: Path) -> None:
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")


def write_broken_npz(path: Path) -> None:
    path.write_bytes(b"PK\x03\x04" + SECRET.encode() + bytes(64))


def write_truncated_npz(path: Path) -> None:
    np.savez_compressed(path, vertices=np.random.default_rng(0).normal(size=(300, 3)), triangles=[[0, 1, 2]])
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def write_npz_missing_key(path: Path) -> None:
    np.savez(path, vertices=OCTAHEDRON.vertices, faces=OCTAHEDRON.triangles)


def write_npz_damaged_member(path: Path) -> None:
    np.savez(path, vertices=OCTAHEDRON.vertices, triangles=OCTAHEDRON.triangles)
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("vertices.npy", members["vertices.npy"][:40])
        archive.writestr("triangles.npy", members["triangles.npy"])


def write_npz_of_objects(path: Path) -> None:
    np.savez(path, vertices=np.array([SECRET, 1], dtype=object), triangles=OCTAHEDRON.triangles)


def write_npy_as_npz(path: Path) -> None:
    with path.open("wb") as file:
        np.save(file, OCTAHEDRON.vertices)


def write_pickle_as_npz(path: Path) -> None:
    path.write_bytes(b"\x80\x04" + SECRET.encode())


def write_npz_of_strings(path: Path) -> None:
    np.savez(path, vertices=np.array([[SECRET] * 3] * 3), triangles=[[0, 1, 2]])


BAD_FILES = [
    ("binary.obj", write_binary_obj, "UTF-8"),
    ("line.obj", write_bad_obj_line, r":3: expected a vertex 'v x y z'"),
    ("face.obj", write_bad_obj_face, r":4: expected a face"),
    ("zero.obj", write_zero_obj_index, r":4: expected a face"),
    ("broken.npz", write_broken_npz, "expected an .npz archive"),
    ("truncated.npz", write_truncated_npz, "expected an .npz archive"),
    ("missing.npz", write_npz_missing_key, "expected an array named 'triangles'"),
    ("damaged.npz", write_npz_damaged_member, "the array 'vertices' is damaged"),
    ("objects.npz", write_npz_of_objects, "the array 'vertices' is damaged or not a plain numeric"),
    ("single.npz", write_npy_as_npz, "found a single .npy array"),
    ("pickle.npz", write_pickle_as_npz, "expected an .npz archive"),
    ("strings.npz", write_npz_of_strings, "expected real numbers"),
]


@pytest.mark.parametrize(("name", "write", "match"), BAD_FILES, ids=[case[0] for case in BAD_FILES])
def test_bad_files_name_the_file_and_what_was_expected(tmp_path: Path, name: str, write, match: str) -> None:
    path = tmp_path / name
    write(path)
    with pytest.raises(MeshError, match=match) as error:
        TriangleMesh.load(path)
    message = str(error.value)
    assert message.startswith(str(path))
    assert SECRET not in message  # never the file's contents


def test_missing_and_unknown_files(tmp_path: Path) -> None:
    with pytest.raises(MeshError, match="cannot read the file"):
        TriangleMesh.load(tmp_path / "nowhere.obj")
    with pytest.raises(MeshError, match="cannot read the file"):
        TriangleMesh.load(tmp_path / "nowhere.npz")
    (tmp_path / "mesh.stl").write_bytes(b"solid")
    with pytest.raises(MeshError, match=r"expected a \.obj or \.npz"):
        TriangleMesh.load(tmp_path / "mesh.stl")


@pytest.mark.parametrize(
    ("name", "write", "match"), BAD_FILES[:1] + BAD_FILES[4:7], ids=["obj", "npz", "cut", "key"]
)
def test_a_fixture_config_reports_a_bad_mesh_as_a_config_error(
    tmp_path: Path, name: str, write, match
) -> None:
    write(tmp_path / name)
    config = tmp_path / "fixture.yaml"
    config.write_text(
        f"fixtures:\n  - name: s\n    kind: surface\n    stiffness: 100.0\n    surface: {{mesh: {{file: {name}}}}}\n"
    )
    with pytest.raises(ConfigError, match=match) as error:
        compliance.load(config)
    assert error.value.key == "fixtures[0].surface.mesh.file"
    assert name in str(error.value) and str(config) in str(error.value)
    assert SECRET not in str(error.value)
