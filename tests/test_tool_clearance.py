"""`core.tool_clearance.ToolClearance` against a brute force over every triangle (numpy), on a
small cavity (1,280 triangles), at random poses (hypothesis): apart from the wall, coal's
capsule distance is the exact segment-to-triangles distance minus the radius; past it, the signed
clearance is the least signed distance of the tool's axis minus its radius, within half the
walk's resolution. Also the tool axis from the tip's quaternion, and the port's cut."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from core.tool_clearance import ToolClearance
from sims.phantoms import sinus_cavity
from teleop.session.anatomy import tool_axis

MESH = sinus_cavity(0, subdivisions=3)  # 1,280 triangles, ~2.5 mm across, facing into the cavity
CORNERS = MESH.vertices[MESH.triangles]  # (T, 3, 3)
RESOLUTION = 0.0002


def _point_triangles(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each point's (P,) distance to every triangle (T,), exactly, and its (P, T) projection side
    (n . (p - a)): inside the face's prism the plane's distance, else the nearest edge's."""
    a, b, c = CORNERS[:, 0], CORNERS[:, 1], CORNERS[:, 2]
    normals = np.cross(b - a, c - a)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    p = points[:, None, :]
    height = np.einsum("ptk,tk->pt", p - a, normals)
    foot = p - height[..., None] * normals
    inside = np.ones(height.shape, dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):  # the foot on the inner side of each edge
        inside &= np.einsum("ptk,tk->pt", np.cross(v - u, foot - u), normals) >= 0.0
    edges = np.stack([_point_segment(p, u, v) for u, v in ((a, b), (b, c), (c, a))]).min(axis=0)
    return np.where(inside, np.abs(height), edges), height


def _point_segment(p: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """|p - segment uv| for points (P, 1, 3) and segments (T, 3): (P, T)."""
    d = v - u
    t = np.clip(np.einsum("ptk,tk->pt", p - u, d) / np.einsum("tk,tk->t", d, d), 0.0, 1.0)
    return np.linalg.norm(p - (u + t[..., None] * d), axis=-1)


def _segment_segments(p0: np.ndarray, p1: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """|segment p0p1 - segment uv| for one segment and (T, 3) segments (Ericson 5.1.9)."""
    d1, d2, r = p1 - p0, v - u, p0 - u
    a, e, f = d1 @ d1, np.einsum("tk,tk->t", d2, d2), np.einsum("tk,tk->t", d2, r)
    c, b = r @ d1, d2 @ d1
    denominator = a * e - b * b
    s = np.where(
        denominator > 1e-30,
        np.clip((b * f - c * e) / np.where(denominator > 1e-30, denominator, 1.0), 0, 1),
        0.0,
    )
    t = (b * s + f) / e
    s = np.where(t < 0.0, np.clip(-c / a, 0, 1), np.where(t > 1.0, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm((p0 + s[:, None] * d1) - (u + t[:, None] * d2), axis=1)


def _crosses(p0: np.ndarray, p1: np.ndarray) -> bool:
    """Whether the segment p0p1 passes through a triangle (Moller-Trumbore on every one)."""
    a, b, c = CORNERS[:, 0], CORNERS[:, 1], CORNERS[:, 2]
    direction = p1 - p0
    e1, e2 = b - a, c - a
    h = np.cross(direction, e2)
    det = np.einsum("tk,tk->t", e1, h)
    ok = np.abs(det) > 1e-18
    inv = 1.0 / np.where(ok, det, 1.0)
    s = p0 - a
    u = inv * np.einsum("tk,tk->t", s, h)
    q = np.cross(s, e1)
    v = inv * (q @ direction)
    t = inv * np.einsum("tk,tk->t", e2, q)
    return bool(np.any(ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)))


def brute_distance(p0: np.ndarray, p1: np.ndarray) -> float:
    """The exact distance from the segment p0p1 to the mesh: 0 if it crosses a triangle, else
    the least of its ends' distances to the triangles and of the triangles' edges' to it."""
    if _crosses(p0, p1):
        return 0.0
    ends = _point_triangles(np.stack((p0, p1)))[0].min()
    a, b, c = CORNERS[:, 0], CORNERS[:, 1], CORNERS[:, 2]
    edges = min(_segment_segments(p0, p1, u, v).min() for u, v in ((a, b), (b, c), (c, a)))
    return float(min(ends, edges))


def brute_signed(points: np.ndarray) -> np.ndarray:
    """Each point's signed distance: its nearest triangle's distance, negative behind its face."""
    distance, height = _point_triangles(points)
    nearest = np.argmin(distance, axis=1)
    rows = np.arange(len(points))
    return np.where(height[rows, nearest] >= 0.0, 1.0, -1.0) * distance[rows, nearest]


@st.composite
def poses(draw):
    tip = np.array([draw(st.floats(-h, h)) for h in (0.012, 0.008, 0.016)])
    axis = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(3)])
    assume(np.linalg.norm(axis) > 0.1)
    axis /= np.linalg.norm(axis)
    length = draw(st.floats(0.002, 0.02))
    shaft = draw(st.floats(0.0002, 0.001))
    bead = draw(st.sampled_from((shaft, 1.5 * shaft)))
    return tip, axis, length, shaft, bead


_GAUGES: dict[tuple[float, float, float], ToolClearance] = {}


def _gauge(length: float, shaft: float, bead: float) -> ToolClearance:
    """One gauge per tool, kept: each next pose is a jump from its last (the seeded search)."""
    key = (length, shaft, bead)
    if key not in _GAUGES:
        _GAUGES.clear()
        _GAUGES[key] = ToolClearance(MESH, length, shaft, bead, resolution=RESOLUTION)
    return _GAUGES[key]


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(poses())
def test_the_clearance_is_the_brute_force_distance(pose) -> None:
    tip, axis, length, shaft, bead = pose
    assume(brute_signed(tip[None])[0] > 0.0)  # the tip in the cavity (a tool wholly outside: no)
    end = tip - length * axis
    gauge = _gauge(length, shaft, bead)
    found = gauge.clearance(tuple(tip.tolist()), tuple(axis.tolist()))
    apart = min(brute_distance(tip, end) - shaft, _point_triangles(tip[None])[0].min() - bead)
    if apart > 1e-7:  # apart from the wall: coal's exact distance
        assert found == pytest.approx(apart, abs=1e-8)
        return
    # touching or past it: the least signed distance along the axis, less the radius there
    d = np.linspace(0.0, length, 401)
    signed = brute_signed(tip - d[:, None] * axis)
    least = min(float(signed.min()) - shaft, float(signed[0]) - bead)
    assert found <= 1e-7
    assert least - 1e-9 - length / 800 <= found <= least + RESOLUTION / 2 + 1e-9


def test_a_tool_through_the_floor_reads_its_depth() -> None:
    """A vertical shaft 3 mm through the floor (its lowest point, straight below the centre):
    the clearance is minus 3 mm minus the radius, within half the resolution."""
    floor = MESH.vertices[np.argmin(MESH.vertices[:, 2])]
    tip = floor + np.array([0.0, 0.0, -0.003])
    gauge = ToolClearance(MESH, 0.01, 0.0005, 0.0005, resolution=RESOLUTION)
    found = gauge.clearance(tuple(tip.tolist()), (0.0, 0.0, -1.0))
    exact = float(brute_signed(tip[None])[0]) - 0.0005
    assert exact < -0.003
    assert exact <= found <= exact + RESOLUTION / 2


def test_the_cut_leaves_the_port_side_unwalked() -> None:
    """Past a cut plane the axis is not walked: a shaft whose only part past the wall lies beyond
    the cut reads coal's contact (<= 0), not that part's depth."""
    top = MESH.vertices[np.argmax(MESH.vertices[:, 2])]
    tip = top + np.array([0.0, 0.0, -0.004])  # 4 mm under the roof, the shaft 4 mm out of it
    cut = (top - np.array([0.0, 0.0, 0.001]), np.array([0.0, 0.0, 1.0]))
    closed = ToolClearance(MESH, 0.008, 0.0003, 0.0003, resolution=RESOLUTION)
    opened = ToolClearance(MESH, 0.008, 0.0003, 0.0003, cut=cut, resolution=RESOLUTION)
    axis = (0.0, 0.0, -1.0)
    assert closed.clearance(tuple(tip.tolist()), axis) < -0.0035  # the shaft's end 4 mm out
    assert -0.0003 <= opened.clearance(tuple(tip.tolist()), axis) <= 0.0


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4))
def test_the_tool_axis_is_the_rotations_z(values) -> None:
    q = np.array(values)
    assume(np.linalg.norm(q) > 0.1)
    q /= np.linalg.norm(q)
    expected = Rotation.from_quat(q).as_matrix()[:, 2]
    np.testing.assert_allclose(tool_axis(tuple(q.tolist())), expected, atol=1e-12)
