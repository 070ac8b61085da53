"""core.so3: each float kernel agrees with its numpy reference, and the frames are what their
docstrings say (right-handed, orthonormal, the given axis as third column)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from hypothesis import given
from hypothesis import strategies as st

from core.so3 import (
    frame_from_z_axis,
    frame_rows_from_z_axis,
    frames_from_z_axes,
    perpendicular_basis,
    perpendicular_rows,
    rotation_from_quaternion,
    rotation_rows,
    skew,
    unit,
)

finite = st.floats(-1.0, 1.0, allow_nan=False)
vectors = st.tuples(finite, finite, finite).filter(lambda v: np.linalg.norm(v) > 1e-3)


@given(vectors, vectors)
def test_skew_is_the_cross_product(a, b) -> None:
    np.testing.assert_allclose(skew(np.array(a)) @ np.array(b), np.cross(a, b), atol=1e-15)


@given(vectors)
def test_perpendicular_kernel_agrees_with_reference(axis) -> None:
    n = unit(axis, "axis")
    rows = np.array(perpendicular_rows(*n.tolist()))
    np.testing.assert_allclose(rows, perpendicular_basis(n), atol=1e-14)
    u, v = rows
    np.testing.assert_allclose(np.cross(u, v), n, atol=1e-12)  # (u, v, n) right-handed
    np.testing.assert_allclose([u @ u, v @ v, u @ n, v @ n, u @ v], [1, 1, 0, 0, 0], atol=1e-12)


@given(vectors)
def test_frame_from_axis_is_a_rotation_with_that_axis(axis) -> None:
    n = unit(axis, "axis")
    frame = frame_from_z_axis(n)
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
    assert np.linalg.det(frame) > 0.0
    np.testing.assert_allclose(frame[:, 2], n, atol=1e-15)
    np.testing.assert_allclose(frames_from_z_axes(n[None])[0], frame, atol=1e-14)
    np.testing.assert_allclose(np.array(frame_rows_from_z_axis(*n.tolist())), frame, atol=0)


@given(st.tuples(finite, finite, finite, finite).filter(lambda q: np.linalg.norm(q) > 1e-3))
def test_quaternion_kernel_agrees_with_reference_and_pinocchio(q) -> None:
    x, y, z, w = np.asarray(q) / np.linalg.norm(q)
    expected = pin.Quaternion(w, x, y, z).toRotationMatrix()
    np.testing.assert_allclose(rotation_from_quaternion([x, y, z, w]), expected, atol=1e-12)
    np.testing.assert_allclose(np.array(rotation_rows(x, y, z, w)), expected, atol=1e-12)


def test_unit_refuses_zero_and_non_finite() -> None:
    for bad in ([0.0, 0.0, 0.0], [np.nan, 0.0, 1.0], [1.0, 2.0]):
        try:
            unit(bad, "direction")
        except ValueError as exc:
            assert "direction" in str(exc)
        else:
            raise AssertionError(f"unit accepted {bad}")
