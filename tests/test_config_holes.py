"""Bad session files: each gets a clear ConfigError naming the file and the key, and `teleop
check` and `teleop run` exit 1 with one line, no traceback. Fixture timeouts last their
seconds at every master-loop rate (issue 12, bug 1)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from conftest import SESSIONS, session_variant

from core.config import MAX_FILE_BYTES, MAX_NUMBER_CHARS, ConfigError, Rates, Reader, read_yaml
from teleop.cli import EXIT_INVALID, main
from teleop.session import TICK_S, load_session

PEEL = (SESSIONS / "membrane_peel.yaml").read_text()


def refused(path: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> str:
    """What `teleop check` and `teleop run` print for `path`; both must exit 1, no traceback."""
    assert main(["check", str(path)]) == EXIT_INVALID
    checked = capsys.readouterr()
    assert main(["run", str(path), "--trace", str(tmp_path / "never.rrd")]) == EXIT_INVALID
    ran = capsys.readouterr()
    assert not (tmp_path / "never.rrd").exists()
    for output in (checked.out + checked.err, ran.out + ran.err):
        assert "Traceback" not in output
        assert str(path) in output
        assert len(output) < 1000  # one short line: values are cut, never expanded
    return checked.out


def write(tmp_path: Path, text: str | bytes, name: str = "bad.yaml") -> Path:
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def test_non_utf8_yaml_is_refused(tmp_path, capsys) -> None:
    path = write(tmp_path, PEEL.encode() + b"# caf\xe9\n")
    assert "UTF-8" in refused(path, tmp_path, capsys)


def test_deep_nesting_is_refused_with_its_line(tmp_path, capsys) -> None:
    path = write(tmp_path, PEEL + "faults: " + "[" * 20000 + "]" * 20000 + "\n")
    line = PEEL.count("\n") + 1
    assert f"line {line}" in refused(path, tmp_path, capsys)


def test_a_5000_digit_integer_is_refused_with_its_line(tmp_path, capsys) -> None:
    path = write(tmp_path, PEEL.replace("  seed: 1", "  seed: " + "7" * 5000, 1))
    line = PEEL.split("  seed: 1")[0].count("\n") + 1
    output = refused(path, tmp_path, capsys)
    assert f"line {line}" in output and f"at most {MAX_NUMBER_CHARS} characters" in output


def test_a_megabyte_number_is_refused_by_its_length(tmp_path, capsys) -> None:
    path = write(tmp_path, PEEL.replace("  seed: 1", "  seed: " + "7" * 1_000_000 + ".5", 1))
    assert "a number of 1000002 characters" in refused(path, tmp_path, capsys)


def test_a_file_over_the_size_bound_is_refused_unread(tmp_path, capsys) -> None:
    path = write(tmp_path, "session: {seed: " + "7" * (MAX_FILE_BYTES + 1) + "}\n")
    assert f"at most {MAX_FILE_BYTES} bytes" in refused(path, tmp_path, capsys)


BOMB = (
    "["
    + ", ".join(
        f"&{a} [" + ", ".join([f"*{b}"] * 9) + "]" for b, a in zip("abcdefgh", "bcdefghi", strict=True)
    )
    + "]"
)


def test_an_alias_bomb_in_a_value_is_shown_cut_short(tmp_path, capsys) -> None:
    # 9^8 leaves if expanded; the message shows a short prefix of the value and the key.
    text = PEEL.replace(
        "  seed: 1",
        '  seed: [&a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"], ' + BOMB[1:],
        1,
    )
    path = write(tmp_path, text)
    assert "session.seed: got [[" in refused(path, tmp_path, capsys)


def test_duplicate_keys_are_refused(tmp_path, capsys) -> None:
    path = write(tmp_path, PEEL + "session: {seed: 1}\n")
    first = PEEL.split("\nsession:")[0].count("\n") + 2
    output = refused(path, tmp_path, capsys)
    assert f"line {PEEL.count(chr(10)) + 1}: got 'session'" in output and f"first at line {first}" in output


@pytest.mark.parametrize(
    ("value", "key"),
    [
        (5, "fixtures.kept_updated"),
        ("slab", "fixtures.kept_updated"),
        ([3], "fixtures.kept_updated[0]"),
        (["floor"], "fixtures.kept_updated[0]"),
    ],
)
def test_kept_updated_is_a_list_of_fixture_names(tmp_path, capsys, value, key) -> None:
    path = session_variant(tmp_path, "surface_following", {"fixtures.kept_updated": value})
    with pytest.raises(ConfigError) as raised:
        load_session(path)
    assert raised.value.key == key
    assert f"{key}: got" in refused(path, tmp_path, capsys)


@pytest.mark.parametrize(
    ("window", "key"),
    [
        ([0.5, 0.2], "fixtures.updater_stall[1]"),
        ([True, 1.0], "fixtures.updater_stall[0]"),
        ([0.1, float("inf")], "fixtures.updater_stall[1]"),
        ([float("nan"), 1.0], "fixtures.updater_stall[0]"),
        ([0.1], "fixtures.updater_stall"),
    ],
)
def test_updater_stall_is_an_ordered_finite_interval(tmp_path, capsys, window, key) -> None:
    path = session_variant(tmp_path, "surface_following", {"fixtures.updater_stall": window})
    with pytest.raises(ConfigError) as raised:
        load_session(path)
    assert raised.value.key == key
    refused(path, tmp_path, capsys)


def test_updater_stall_in_order_is_read_in_seconds(tmp_path) -> None:
    path = session_variant(tmp_path, "surface_following", {"fixtures.updater_stall": [1, 1.5]})
    assert load_session(path).teleop.updater_stall == (1.0, 1.5)


@pytest.mark.parametrize("count", [6, 8, 100_000])
def test_a_joint_vector_of_the_wrong_length_is_refused(tmp_path, capsys, count) -> None:
    # The arm has 7 joints; the length is checked before any entry is read.
    path = session_variant(tmp_path, "surface_following", {"sim.robot.q": [0.0] * count})
    with pytest.raises(
        ConfigError, match=r"sim\.robot\.q: got \[0\.0, 0\.0, 0\.0, 0\.0, \.\.\.\], expected a list of 7"
    ):
        load_session(path)
    refused(path, tmp_path, capsys)


def test_a_file_outside_the_session_folder_is_named_never_shown(tmp_path, capsys) -> None:
    secret = tmp_path / "private" / "notes.txt"
    secret.parent.mkdir()
    secret.write_text("the-secret-first-line: 12345\n")
    (tmp_path / "sessions").mkdir()
    path = session_variant(
        tmp_path / "sessions", "surface_following", {"fixtures.file": "../private/notes.txt"}
    )
    output = refused(path, tmp_path, capsys)
    assert "notes.txt" in output and "the-secret" not in output and "12345" not in output


def test_etc_passwd_as_a_fixture_file_is_not_echoed(tmp_path, capsys) -> None:
    passwd = Path("/etc/passwd")
    if not passwd.is_file():
        pytest.skip("no /etc/passwd on this system")
    first = passwd.read_text().splitlines()[0]
    path = session_variant(
        tmp_path, "surface_following", {"fixtures.file": "../../../../../../../../etc/passwd"}
    )
    output = refused(path, tmp_path, capsys)
    assert "passwd" in output and first not in output and first.split(":")[0] + ":" not in output


def test_values_inside_the_session_folder_are_shown(tmp_path) -> None:
    # The withholding is for files outside the folder: a fixture file beside the session shows.
    (tmp_path / "fixture.yaml").write_text(
        "fixtures:\n  - {name: a, kind: point, point: [0, 0], stiffness: 1}\n"
    )
    path = session_variant(tmp_path, "surface_following", {"fixtures.file": "fixture.yaml"})
    with pytest.raises(ConfigError, match=r"fixtures\[0\]\.point: got \[0, 0\], expected a list of 3"):
        load_session(path)


def test_a_fixture_file_outside_the_folder_shows_its_values_once_it_is_one(tmp_path) -> None:
    # The shipped sessions use ../fixtures/: a file that proves to be a fixture file (a mapping
    # with a fixtures list) is the user's config, and its errors say what the value was.
    (tmp_path / "fixtures").mkdir()
    (tmp_path / "fixtures" / "fixture.yaml").write_text(
        "fixtures:\n  - {name: a, kind: point, point: [0, 0], stiffness: 1}\n"
    )
    (tmp_path / "sessions").mkdir()
    path = session_variant(
        tmp_path / "sessions", "surface_following", {"fixtures.file": "../fixtures/fixture.yaml"}
    )
    with pytest.raises(ConfigError, match=r"fixtures\[0\]\.point: got \[0, 0\], expected a list of 3"):
        load_session(path)


@pytest.mark.parametrize("rate", [1000.0, 500.0, 250.0, 200.0])
def test_a_fixture_timeout_lasts_its_seconds_at_every_master_loop_rate(tmp_path, rate) -> None:
    # Bug 1: at 500 Hz the 0.04 s timeout was 40 cycles of the master loop, 0.08 s.
    fixture = yaml.safe_load((SESSIONS.parent / "fixtures" / "teleop_slab.yaml").read_text())
    fixture["fixtures"][0]["timeout"] = 0.04
    (tmp_path / "slab.yaml").write_text(yaml.safe_dump(fixture))
    changes = {"session.master_loop_rate_hz": rate, "fixtures.file": str(tmp_path / "slab.yaml")}
    config = load_session(session_variant(tmp_path, "surface_following", changes))
    cycles = config.teleop.fixtures["slab"].remaining_cycles
    assert cycles == round(0.04 * rate)
    assert cycles * config.master_every * TICK_S == pytest.approx(0.04, abs=1e-12)


def test_a_timeout_that_is_not_whole_master_loop_cycles_is_refused(tmp_path) -> None:
    # 0.05 s is 12.5 cycles at 250 Hz: refused, not rounded, and the error says what would do.
    fixture = yaml.safe_load((SESSIONS.parent / "fixtures" / "teleop_slab.yaml").read_text())
    fixture["fixtures"][0]["timeout"] = 0.05
    (tmp_path / "slab.yaml").write_text(yaml.safe_dump(fixture))
    changes = {"session.master_loop_rate_hz": 250, "fixtures.file": str(tmp_path / "slab.yaml")}
    path = session_variant(tmp_path, "surface_following", changes)
    with pytest.raises(
        ConfigError,
        match=r"slab\.yaml: fixtures\[0\]\.timeout: got 0\.05, .*250 Hz \(12\.5 cycles; 0\.048 s and 0\.052 s are whole\)",
    ):
        load_session(path)


def test_rates_are_positive_and_finite() -> None:
    assert Rates(master_loop_hz=500.0).master_loop_hz == 500.0
    for bad in (0.0, -1.0, float("inf"), float("nan"), True):
        with pytest.raises(ValueError, match="master_loop_hz"):
            Rates(master_loop_hz=bad)


def test_read_yaml_reads_exponents_as_floats_and_refuses_flow_duplicates(tmp_path) -> None:
    assert read_yaml(write(tmp_path, "a: 1e-3\nb: {c: 2}\n")) == {"a": 0.001, "b": {"c": 2}}
    with pytest.raises(ConfigError, match=r"line 2: got 'c', expected a key given once"):
        read_yaml(write(tmp_path, "a: 1\nb: {c: 2, c: 3}\n"))


def test_reader_messages_keep_the_form_file_key_value_expected() -> None:
    reader = Reader("s.yaml")
    error = reader.fail("sim.robot.q[2]", "x" * 500, "a finite number")
    assert str(error).startswith("s.yaml: sim.robot.q[2]: got 'xxx")
    assert str(error).endswith("xxx', expected a finite number")
    assert "..." in str(error) and len(str(error)) < 150
    with pytest.raises(ConfigError, match=r"s\.yaml: t\.n: got True, expected a finite number \(m\)"):
        reader.number(True, "t.n", unit="m")
    with pytest.raises(ConfigError, match=r"t\.n: got 2\.0, expected a number <= 1"):
        reader.number(2.0, "t.n", maximum=1.0)
    assert reader.cycles(0.05, "t", 500.0) == 25


# What a review found after the first round: values read nowhere, or read and never bounded.
@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"session.name": [1, 2]}, r"session\.name: got \[1, 2\], expected a non-empty string"),
        ({"session.name": "../../x"}, r"session\.name: got '\.\./\.\./x', expected letters, digits"),
        ({"session.duration": 1e300}, r"session\.duration: got 1e\+300, expected at most 86400 s"),
        ({"operator.hand": {"stiffness": 1e308}}, r"operator\.hand\.stiffness: .*<= 10000"),
        ({"operator.script": [{"move_by": [0, 0, -1e308]}]}, r"script\[0\]\.move_by: .*within \+-2 m"),
        (
            {"operator.script": [{"hold": 1e308}]},
            r"script\[0\]\.hold: got 1e\+308, expected a number <= 86400",
        ),
        ({"operator.script": [{"move_by": [0, 0, 0.01], "speed": 1e308}]}, r"script\[0\]\.speed: .*<= 10"),
        ({"sim": []}, r"sim: got \[\], expected a mapping"),
        ({"scaling": 0}, r"scaling: got 0, expected a mapping"),
        ({"master": {"device": "Nope"}}, r"master: .*no master section: it is teleoperation's"),
    ],
    ids=[
        "name-list",
        "name-path",
        "duration",
        "hand",
        "move_by",
        "hold",
        "speed",
        "sim",
        "scaling",
        "master",
    ],
)
def test_what_the_review_found_is_refused(tmp_path, capsys, changes, message) -> None:
    path = session_variant(tmp_path, "membrane_peel", changes)
    with pytest.raises(ConfigError, match=message):
        load_session(path)
    refused(path, tmp_path, capsys)


def test_a_fixture_file_given_to_run_is_named_as_one(tmp_path, capsys) -> None:
    path = SESSIONS.parent / "fixtures" / "floor.yaml"
    assert main(["run", str(path), "--trace", str(tmp_path / "never.rrd")]) == EXIT_INVALID
    output = capsys.readouterr().err
    assert "this is a fixture file" in output and "Traceback" not in output
