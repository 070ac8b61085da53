"""The curved needle (core/needle.py) and the constraints on a tool frame other than the tip
(teleop/controller/constraints/frame.py): geometry by hand, the needle frames' velocity
Jacobian by finite differences of the arm's forward kinematics, OnToolPoint's rows against the
point's own Jacobian, and the phases' constraint sets."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from core.needle import Needle, bite_geometry
from core.so3 import skew
from sims.robots import ARM_HOME
from sims.urdf import iiwa_tool_urdf
from teleop.controller.constraints import Constraint, MoveAlongLine, RotateAboutLine, StayOnPoint
from teleop.controller.constraints.base import FixedRows
from teleop.controller.constraints.frame import OnToolPoint, PhaseConstraints
from teleop.controller.state import CycleState


@pytest.fixture(scope="module")
def arm():
    model = pin.buildModelFromXML(iiwa_tool_urdf())
    return model, model.getFrameId("tool_tip")


def _pose(model, frame, q):
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[frame].homogeneous


def test_default_needle_by_hand() -> None:
    """r = 8 mm, 135 degrees: the butt at the tip, the centre r along the tool axis, and the point
    the butt (-r z from the centre) turned 135 degrees about -y: (r sin 135, 0, r - r cos 135)."""
    needle = Needle()
    r = 0.008
    assert np.allclose(needle.center_offset, [0.0, 0.0, r], atol=1e-15)
    assert np.allclose(
        needle.point_offset, [r * math.sin(0.75 * math.pi), 0.0, r - r * math.cos(0.75 * math.pi)]
    )
    assert np.linalg.norm(needle.point_offset - needle.center_offset) == pytest.approx(r, rel=1e-12)
    # the mount turns the whole needle about its axis through the butt: distances are kept
    turned = Needle(mount=0.6)
    assert np.linalg.norm(turned.point_offset) == pytest.approx(
        np.linalg.norm(needle.point_offset), rel=1e-12
    )
    assert turned.center_offset[1] == 0.0 and turned.center_offset[0] == pytest.approx(-r * math.sin(0.6))


@pytest.mark.parametrize(
    "bad", [{"radius": 0.0}, {"arc": 2 * math.pi}, {"axis": (0.0, 0.0, 1.0)}, {"mount": 4.0}]
)
def test_needle_refuses_bad_geometry(bad) -> None:
    with pytest.raises(ValueError, match="needle"):
        Needle(**bad)


@pytest.mark.parametrize("frame", ["point", "center"])
def test_frame_jacobian_matches_finite_differences(arm, frame) -> None:
    """J_v - [R o]x J_w against the central difference of the frame's position (h = 1e-6 rad)."""
    model, tip = arm
    needle = Needle(axis=(1.0, 0.0, 0.0), mount=0.3)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = ARM_HOME + rng.uniform(-0.3, 0.3, model.nq)
        data = model.createData()
        jacobian = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)
        analytic = needle.point_jacobian(data.oMf[tip].homogeneous, jacobian, frame)
        numeric = np.zeros((3, model.nv))
        for i in range(model.nv):
            step = np.zeros(model.nv)
            step[i] = 1e-6
            ahead = needle.world_point(_pose(model, tip, pin.integrate(model, q, step)), frame)
            behind = needle.world_point(_pose(model, tip, pin.integrate(model, q, -step)), frame)
            numeric[:, i] = (ahead - behind) / 2e-6
        assert np.abs(analytic - numeric).max() < 1e-8


def test_bite_geometry_by_hand() -> None:
    """Entry and exit 8 mm apart along x, normal z, r = 8 mm: the centre over the midpoint at
    sqrt(64 - 16) mm, the axis u x n = -y; both points at r from the centre."""
    needle = Needle()
    entry, exit_point = np.array([0.1, 0.2, 0.3]), np.array([0.108, 0.2, 0.3])
    center, axis = bite_geometry(needle, entry, exit_point, np.array([0.0, 0.0, 2.0]))
    assert np.allclose(center, [0.104, 0.2, 0.3 + math.sqrt(48.0) * 1e-3], atol=1e-15)
    assert np.allclose(axis, [0.0, -1.0, 0.0])
    for point in (entry, exit_point):
        assert np.linalg.norm(point - center) == pytest.approx(0.008, rel=1e-12)
    with pytest.raises(ValueError, match="entry-exit"):
        bite_geometry(needle, entry, entry + [0.02, 0.0, 0.0], np.array([0.0, 0.0, 1.0]))


def test_on_tool_point_rows_are_the_points_rows(arm) -> None:
    """StayOnPoint on the needle point: the rows C J_tip equal (C_v J_point) / |[C_v, C_v' ]|,
    the bound (h0 - K p_point) / norm, with J_point the needle's own point Jacobian."""
    model, tip = arm
    needle = Needle()
    state = CycleState(model, tip)
    state.update(ARM_HOME + 0.05)
    target = needle.world_point(state.tip_pose) + [1e-4, -2e-4, 3e-4]
    inner = StayOnPoint("stay", target, 1e-5)
    rows = OnToolPoint(inner, needle.point_offset, "point").rows(state)
    form = inner.fixed()
    point = needle.world_point(state.tip_pose)
    unnormalized = form.coefficients[:, :3] @ needle.point_jacobian(state.tip_pose, state.jacobian)
    arm_vector = state.tip_rotation @ needle.point_offset
    norms = np.sqrt(1.0 + np.sum(np.cross(form.coefficients[:, :3], arm_vector) ** 2, axis=1))
    assert np.allclose(rows.matrix, unnormalized / norms[:, None], atol=1e-12)
    assert np.allclose(rows.bound, (form.offsets - form.gain @ point) / norms, atol=1e-15)
    assert np.allclose(np.linalg.norm(rows.coefficients, axis=1), 1.0)
    assert rows.labels[0] == "stay[x>=]@point"
    with pytest.raises(ValueError, match="fixed-form"):
        OnToolPoint(_Bare(), np.zeros(3), "x")


class _Bare(Constraint):  # no fixed form
    name = "bare"


def test_phase_constraints_switch_rows_without_reallocating(arm) -> None:
    """Phase 0 (a line: 4 rows) then phase 1 (a point and a rotation: 6 + 4): each write gives
    its phase's rows exactly (the constraints' own rows in order), in the same buffers."""
    model, tip = arm
    state = CycleState(model, tip)
    state.update(ARM_HOME)
    line = MoveAlongLine("line", np.zeros(3), np.array([0, 0, 1.0]))
    rotate = RotateAboutLine("rotate", np.array([0, 0, 1.0]))
    stay = StayOnPoint("stay", np.zeros(3))
    phases = PhaseConstraints("task", [(line,), (stay, rotate)])
    assert phases.row_count == 10 and phases.variable_rows
    coefficients, bound = np.zeros((10, 6)), np.zeros(10)
    buffers = (coefficients.ctypes.data, bound.ctypes.data)
    assert phases.write(state, coefficients, bound) == 4 and phases.labels() == line.labels()
    own = line.rows(state)
    assert np.array_equal(coefficients[:4], own.coefficients) and np.array_equal(bound[:4], own.bound)
    phases.select(1)
    assert phases.write(state, coefficients, bound) == 10
    assert phases.labels() == stay.labels() + rotate.labels()
    first, second = stay.rows(state), rotate.rows(state)
    assert np.array_equal(coefficients, np.vstack((first.coefficients, second.coefficients)))
    assert np.array_equal(bound, np.concatenate((first.bound, second.bound)))
    assert (coefficients.ctypes.data, bound.ctypes.data) == buffers
    with pytest.raises(ValueError, match="phase 2"):
        phases.select(2)


class _Mixed(FixedRows):
    """Rows with both a linear and an angular part (C_v, C_w both nonzero)."""

    name = "mixed"

    def __init__(self, coefficients: np.ndarray) -> None:
        self._fix(coefficients, np.array([1e-4, -2e-4, 3e-4]), coefficients[:, :3], ["a", "b", "c"])


def test_on_tool_point_rows_with_an_angular_part(arm) -> None:
    """A RotateAboutLine on a tool point: its rows have no linear part, so the arm changes
    nothing (the rows are the inner ones). Rows with both parts: C [dp_tip; dtheta] (times
    the norm) is the inner row's C_v dp_point + C_w dtheta with dp_point = dp_tip + dtheta x
    (R o), for random twists; and the loop's write equals its readable reference."""
    model, tip = arm
    needle = Needle(axis=(1.0, 0.0, 0.0), mount=0.4)
    state = CycleState(model, tip)
    state.update(ARM_HOME + 0.07)
    rotate = RotateAboutLine("turn", np.array([0.3, -0.4, 0.866]), 1e-6)
    on_point = OnToolPoint(rotate, needle.point_offset, "point")
    assert np.array_equal(on_point.rows(state).coefficients, rotate.rows(state).coefficients)
    assert np.array_equal(on_point.rows(state).bound, rotate.rows(state).bound)
    rng = np.random.default_rng(5)
    inner = _Mixed(rng.normal(size=(3, 6)))
    mixed = OnToolPoint(inner, needle.center_offset, "center")
    rows = mixed.rows(state)
    form = inner.fixed()
    arm_vector = state.tip_rotation @ needle.center_offset
    norms = np.linalg.norm(
        np.hstack(
            (form.coefficients[:, :3], form.coefficients[:, 3:] - form.coefficients[:, :3] @ skew(arm_vector))
        ),
        axis=1,
    )
    for _ in range(5):
        dp, dtheta = rng.normal(size=3), rng.normal(size=3)
        point_motion = dp + np.cross(dtheta, arm_vector)
        expected = form.coefficients[:, :3] @ point_motion + form.coefficients[:, 3:] @ dtheta
        assert np.allclose(norms * (rows.coefficients @ np.concatenate((dp, dtheta))), expected, atol=1e-12)
    assert np.allclose(norms * rows.bound, form.offsets - form.gain @ (state.tip_position + arm_vector))
    for constraint in (on_point, mixed):
        fast = (np.zeros((constraint.row_count, 6)), np.zeros(constraint.row_count))
        slow = (np.zeros((constraint.row_count, 6)), np.zeros(constraint.row_count))
        constraint.write(state, *fast)
        constraint.reference_write(state, *slow)
        assert np.allclose(fast[0], slow[0], rtol=0, atol=1e-15) and np.allclose(fast[1], slow[1], atol=1e-18)


def test_needle_frames_are_precomputed_as_their_reference() -> None:
    needle = Needle(axis=(1.0, 0.0, 0.0), mount=0.4)
    for frame in ("tip", "center", "point"):
        assert np.array_equal(needle.frame_offset(frame), needle.reference_frame_offset(frame))
    assert not needle.frame_offset("point").flags.writeable  # shared: nobody may change it
    with pytest.raises(ValueError, match="needle frame 'butt'"):
        needle.frame_offset("butt")
