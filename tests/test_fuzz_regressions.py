"""The minimal examples of what the config fuzzer (test_fuzz_configs.py) found, one test each:
every one ends in a one-line ConfigError naming the file and the key."""

from __future__ import annotations

import warnings

import pytest
from conftest import SESSIONS, session_variant

import compliance
from core.config import ConfigError
from teleop.cli import EXIT_INVALID, main
from teleop.session import load_session


def refused(path, key: str) -> ConfigError:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow warning would mean a NaN or inf got in
        with pytest.raises(ConfigError) as caught:
            load_session(path)
    error = caught.value
    assert error.file == str(path)
    assert error.key == key, error
    return error


def test_a_key_with_a_line_break_character_is_shown_escaped_on_one_line(tmp_path, capsys) -> None:
    # "\x1e" (record separator) is a line boundary for str.splitlines: the key is shown escaped.
    path = session_variant(tmp_path, "membrane_peel", {"\x1e": 0})
    error = refused(path, "\\x1e")
    assert len(str(error).splitlines()) == 1
    assert main(["check", str(path)]) == EXIT_INVALID
    assert capsys.readouterr().out.splitlines() == [f"ERROR {error}"]


@pytest.mark.parametrize("line", [[1e300, 0.0, 0.0], [0.0, 0.0, 0.0], [1e-300, 0.0, 0.0]])
def test_a_membrane_line_without_a_finite_nonzero_length_is_refused(tmp_path, line) -> None:
    # Normalising it gave zeros (|v|^2 overflowed to inf) or NaN (0 / 0), silently.
    path = session_variant(tmp_path, "membrane_peel", {"sim.tissue.path": {"line": line}})
    error = refused(path, "sim.tissue.path.line")
    assert "non-zero direction of finite length" in str(error)


@pytest.mark.parametrize("center", [[1e300, 0.0, 0.0], [0.0005, 0.0, 0.139]])
def test_a_membrane_circle_centered_at_infinity_or_on_the_front_is_refused(tmp_path, center) -> None:
    # The radius overflowed to inf (an accepted circle) or was 0.
    path = session_variant(tmp_path, "membrane_peel", {"sim.tissue.path": {"circle": center}})
    refused(path, "sim.tissue.path.circle")


def test_a_slab_normal_whose_squared_length_overflows_is_refused(tmp_path) -> None:
    path = session_variant(tmp_path, "surface_following", {"sim.tissue.normal": [0.0, 0.0, 1e200]})
    refused(path, "sim.tissue.normal")


def test_a_huge_quaternion_is_refused_without_an_overflow(tmp_path) -> None:
    # Its norm was computed by squaring (inf, with an overflow warning); hypot does not overflow.
    path = tmp_path / "floor.yaml"
    source = (SESSIONS.parent / "fixtures" / "floor.yaml").read_text()
    path.write_text(source.replace("quaternion_xyzw: [0, 0, 0, 1]", "quaternion_xyzw: [0, 0, 0, 1e300]"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ConfigError) as caught:
            compliance.load(path)
    assert caught.value.key.endswith("rotation.quaternion_xyzw"), caught.value
    assert "unit quaternion" in str(caught.value)


def test_boundary_plane_normals_whose_squares_overflow_are_refused(tmp_path) -> None:
    # np.linalg.norm gave inf and the normal was normalised to zeros, silently.
    plane = {"kind": "boundary_planes", "name": "wall", "points": [[0, 0, 0]], "normals": [[0, 0, 1e200]]}
    path = session_variant(tmp_path, "membrane_peel", {"controller.constraints": [plane]})
    refused(path, "controller.constraints[0].normals")


def test_a_mesh_path_with_a_line_separator_is_shown_escaped_on_one_line(tmp_path) -> None:
    # The message's "looked for <path>" quoted the path as it was, U+2028 and all.
    path = tmp_path / "mesh.yaml"
    source = (SESSIONS.parent / "fixtures" / "surface_mesh.yaml").read_text()
    path.write_text(source.replace("file: meshes/", "file: m\u2028eshes/"))
    with pytest.raises(ConfigError) as caught:
        compliance.load(path)
    assert caught.value.key == "fixtures[0].surface.mesh.file"
    assert len(str(caught.value).splitlines()) == 1
    assert "m\\u2028eshes" in str(caught.value)
