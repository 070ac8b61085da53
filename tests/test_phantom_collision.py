"""Phantoms in the physics (`collide: true`): the sinus walls push back, through a port opened
where the tool enters (`sims.phantoms.open_port`), on a 20,480-triangle copy of the cavity; a
wall's contact on the tip bead is a tip force, on the shaft it is not (docs/tissue.md,
"Phantoms that collide")."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from conftest import SESSIONS

from core.mesh import MeshQuery, TriangleMesh
from sims.config import parse_sim
from sims.errors import SimError
from sims.phantoms import SINUS_COLLISION_SUBDIVISIONS, load_into, open_port, sinus_cavity

SINUS = yaml.safe_load((SESSIONS / "sinus_forbidden_region.yaml").read_text())
BEAD = 0.00045  # m: the tip bead's radius, the 0.9 mm shaft's (sims/urdf.py)


def test_the_collision_copy_lies_within_25_um_of_the_full_cavity() -> None:
    full, coarse = sinus_cavity(0), sinus_cavity(0, subdivisions=SINUS_COLLISION_SUBDIVISIONS)
    assert len(coarse.triangles) == 20_480
    query = MeshQuery(coarse)
    sample = full.vertices[np.random.default_rng(0).choice(len(full.vertices), 5000, replace=False)]
    distance = np.array([abs(query.signed_distance(v)) for v in sample])
    assert distance.max() < 25e-6  # against the controller's 0.5 mm margin
    assert distance.max() > 0.0  # a coarser mesh, not the same one


def test_a_port_removes_exactly_the_triangles_near_its_half_line() -> None:
    mesh = sinus_cavity(1, subdivisions=4)
    point, axis, radius = np.array([0.0, 0.0, 0.005]), np.array([0.0, 0.0, 1.0]), 0.004
    opened = open_port(mesh, point, axis, radius)

    def near(triangles: np.ndarray) -> np.ndarray:
        corners = mesh.vertices[triangles]
        samples = np.concatenate((corners, corners.mean(axis=1, keepdims=True)), axis=1) - point
        across = np.hypot(samples[..., 0], samples[..., 1])
        return ((across < radius) & (samples[..., 2] > 0)).any(axis=1)

    kept = {tuple(t) for t in opened.triangles.tolist()}
    cut = np.array([tuple(t) not in kept for t in mesh.triangles.tolist()])
    np.testing.assert_array_equal(cut, near(mesh.triangles))
    assert 0 < cut.sum() < len(mesh.triangles) // 4  # a hole in the roof, not the cavity gone
    # Nothing below the port's point is touched (the floor and the walls the tool works at).
    below = (mesh.vertices[mesh.triangles][..., 2] < point[2]).all(axis=1)
    assert not (cut & below).any()
    with pytest.raises(SimError, match="opens nothing"):
        open_port(mesh, np.array([0.0, 0.0, 1.0]), axis, radius)


def _sinus_side():
    sim = {**SINUS["sim"], "tip_sensor": {"noise": 0.0}, "handle_sensor": {"noise": 0.0}}
    return parse_sim(sim, "sinus.yaml")


def test_the_sinus_floor_stops_the_tip_and_the_tip_sensor_feels_it() -> None:
    config = _sinus_side()
    side = config.build()
    robot = side.robot
    q = robot.measured_jp().copy()
    q[2] -= 0.003  # the floor is 2 mm under the tip: command the tip 1 mm through it
    robot.servo_jp(q)
    for _ in range(1500):
        side.step()
    on_tip, on_rest = side.phantom_contact()
    # The wall pushes back: the bead rests on the floor (its centre one radius above the wall),
    # though the stage was sent 1 mm further, and the push is on the tip bead only.
    geometry = config.phantom_geometry()
    surface = MeshQuery(TriangleMesh(geometry["vertices"], geometry["triangles"]))
    assert surface.signed_distance(robot.tip_point()) == pytest.approx(BEAD, abs=5e-5)
    assert on_tip > 1.0 and on_rest == 0.0
    # The tip sensor's joint carries it: the exact tip wrench is the contact's, pushing down on
    # the floor (the force on the environment), up to the bead's inertia at rest (none).
    assert side.tip_wrench[2] == pytest.approx(-on_tip, rel=2e-3)
    assert side.phantom_peak[0] >= on_tip
    side.world.close()


def test_a_wall_on_the_shaft_is_no_tip_force() -> None:
    # A wall of two triangles 1 mm beside the shaft, from 5 to 25 mm above the tip: moving the
    # stage into it presses the shaft, not the bead.
    sim = {"robot": SINUS["sim"]["robot"], "tip_sensor": {"noise": 0.0}, "handle_sensor": {"noise": 0.0}}
    side = parse_sim(sim, "wall.yaml").build()
    robot = side.robot
    tip = robot.tip_point()
    x, low, high = tip[0] + 0.001, tip[2] + 0.005, tip[2] + 0.025
    wall = np.array([[x, -0.01, low], [x, 0.01, low], [x, 0.01, high], [x, -0.01, high]])
    side.phantom_body = load_into(side.world, TriangleMesh(wall, np.array([[0, 1, 2], [0, 2, 3]])))
    q = robot.measured_jp().copy()
    for _ in range(20):
        q[0] += 0.0001
        robot.servo_jp(q)
        for _ in range(50):
            side.step()
        if side.phantom_contact()[1] > 0.0:
            break
    for _ in range(500):
        side.step()
    on_tip, on_rest = side.phantom_contact()
    assert on_rest > 1.0 and on_tip == 0.0
    assert np.abs(side.tip_wrench[:3]).max() < 1e-6  # the tip sensor sees none of it
    assert abs(side.handle_force_sensed[0]) > 0.1  # the handle sensor does (as a hand force)
    assert robot.tip_point()[0] < x - BEAD  # the shaft did not go through: the tool pivots on it
    side.world.close()


def test_without_its_boundary_the_sinus_session_meets_the_walls_and_says_so(tmp_path) -> None:
    # The shipped script pushes the tool 6 mm down; the floor is 2 mm under the tip. Without the
    # controller's boundary the physics' floor is what stops it: contact events, and the bead's
    # push felt at the tip sensor's joint within Coulomb's cone (friction 0.3).
    from conftest import session_variant

    from teleop.session import load_session, run_session
    from teleop.trace import read_events

    path = session_variant(tmp_path, "sinus_forbidden_region", {"controller.constraints": []})
    record: dict = {}
    summary = run_session(load_session(path), tmp_path / "walls.rrd", record=record, duration=2.0)
    contact = record["phantom/contact"]
    touching = contact[:, 0] > 0.0
    assert touching.sum() > 20 and summary["phantom_contacts"] >= 1
    # A rigid floor against a stiff robot: tens of newtons, far past the tip sensor's range,
    # which says so (a fault, with its events) and backs the tip off: the tool bounces.
    assert contact[:, 0].max() > 1.0 and summary["faults"]["tip_sensor_saturated"] >= 1
    assert not (contact[:, 1] > 0.0).any()  # the bead touched, never the shaft
    assert summary["phantom_peak_tip_force_n"] == pytest.approx(contact[:, 0].max())
    # The headline figure is the true tip force, the wall's on the bead included.
    assert summary["peak_tip_force_n"] == pytest.approx(contact[:, 0].max())
    events = [text for _, text in read_events(tmp_path / "walls.rrd") if text.startswith("phantom contact:")]
    assert len(events) == summary["phantom_contacts"]
    exact = np.linalg.norm(record["tip/force_exact"][touching], axis=1)
    normal = contact[touching, 0]
    assert np.all(exact >= normal * (1 - 1e-2) - 1e-6)
    assert np.all(exact <= normal * np.hypot(1.0, 0.3) * (1 + 1e-2) + 1e-6)
    geometry = load_session(path).sim.phantom_geometry()
    surface = MeshQuery(TriangleMesh(geometry["vertices"], geometry["triangles"]))
    lowest = min(surface.signed_distance(tip) for tip in record["tip/position"][::10])
    assert lowest > BEAD - 1e-4  # the bead never sank into the wall


@pytest.mark.parametrize(
    ("port", "key"),
    [(None, "sim.phantom.collide"), ({"point": [0.012, 0.0, 0.143], "radius": 0.009}, "sim.phantom.port")],
)
def test_a_phantom_crossing_the_tool_where_it_starts_is_refused_before_the_run(tmp_path, port, key) -> None:
    # No port, or one 12 mm off the shaft: the roof crosses the 60 mm shaft at its start pose,
    # which the physics would push out at once with newtons (found in review: 1.1 kN on the shaft).
    from conftest import session_variant

    from core.config import ConfigError
    from teleop.session import load_session, run_session

    path = session_variant(tmp_path, "sinus_forbidden_region", {"sim.phantom.port": port})
    with pytest.raises(ConfigError) as error:
        run_session(load_session(path), tmp_path / "crossing.rrd", duration=0.01)
    assert error.value.key == key
    assert "clear of the tool at its start pose" in error.value.expected


def test_teleop_run_refuses_a_phantom_crossing_the_tool_in_one_error_line(tmp_path) -> None:
    """The command line says it as a refusal (exit 1, one ERROR line naming the file and the
    key), not as a session that failed inside the simulation, and PyBullet's banner stays off
    stderr (found by the config fuzzer on a freehand file)."""
    import subprocess
    import sys

    from conftest import session_variant

    path = session_variant(tmp_path, "sinus_forbidden_region", {"sim.phantom.port": None})
    command = [sys.executable, "-m", "teleop.cli", "run", str(path), "--duration", "0.01"]
    done = subprocess.run(
        [*command, "--trace", str(tmp_path / "crossing.rrd"), "--json"], capture_output=True, text=True
    )
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 1 and len(lines) == 1, done.stderr
    assert lines[0].startswith(f"ERROR {path}: sim.phantom.collide: got True, expected a phantom clear")
    assert "refused before the run" in lines[0] and "the session failed" not in lines[0]
