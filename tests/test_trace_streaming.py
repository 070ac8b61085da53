"""The trace is written a chunk at a time as the run goes: a run killed or interrupted leaves
every chunk written before readable by rerun's own reader, with the very values a complete run
of the same seed records over those ticks (the session is deterministic); a signal that stops
the run is an event and an exit code of 128 + its number; a file cut short is read back to its
last complete chunk and said to be cut; a new run replaces a stale file at its path."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from core.config import ConfigError
from teleop.session import load_session, run_session
from teleop.session.config import TICK_S, TRACE_CHUNK_S
from teleop.trace import (
    FOOTER_MAX_WRITES,
    TraceReadError,
    TraceRecorder,
    TraceWriteError,
    read_events,
    read_trace,
)
from teleop.trace_file import complete_prefix

ROOT = Path(__file__).resolve().parents[1]
PEEL = ROOT / "configs" / "sessions" / "membrane_peel.yaml"
CHUNK = round(TRACE_CHUNK_S / TICK_S)  # ticks (the default)
WALL_CLOCK = {"controller/solve_us"}  # differs run to run: not compared
CHUNKS_BEFORE_SIGNAL = 3


def _ticks_read(path: Path) -> int:
    """The ticks of `tissue/force` the file holds so far (0 while nothing is readable)."""
    try:
        channels = read_trace(path)
    except (TraceReadError, OSError):
        return 0
    return len(channels["tissue/force"][0]) if "tissue/force" in channels else 0


def _run_until_chunks(trace: Path, chunks: int) -> subprocess.Popen:
    """A real `teleop run` of 60 s writing `trace`, once the file holds `chunks` chunks."""
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "teleop.cli",
            "run",
            "membrane_peel",
            "--duration",
            "60",
            "--trace",
            str(trace),
        ],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60.0  # start-up (imports, the world) is a few seconds
    while _ticks_read(trace) < chunks * CHUNK:
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            pytest.fail(f"the run wrote fewer than {chunks} chunks (exit code {process.returncode})")
        time.sleep(0.05)
    return process


def _wait_until_finished(trace: Path, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while not complete_prefix(trace).finished:
        if time.monotonic() > deadline:
            pytest.fail(f"{trace}: the writer did not close the file within {timeout} s")
        time.sleep(0.05)


@pytest.fixture(scope="module")
def complete_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    """Every channel of an uninterrupted in-process run of the same session and seed, long
    enough to cover the ticks a signalled run gets to."""
    record: dict[str, np.ndarray] = {}
    run_session(
        load_session(PEEL), tmp_path_factory.mktemp("complete") / "peel.rrd", duration=6.0, record=record
    )
    return record


def _assert_prefix_of(channels: dict, complete: dict[str, np.ndarray], at_least: int) -> dict[str, int]:
    """Each channel read holds ticks 0..n-1 (n >= at_least), equal bit for bit to the complete
    run's; returns n per channel."""
    assert set(channels) == set(complete)
    lengths = {}
    for entity, (ticks, values) in channels.items():
        n = len(ticks)
        assert n >= at_least, entity
        np.testing.assert_array_equal(ticks, np.arange(n), err_msg=entity)
        if entity not in WALL_CLOCK:
            np.testing.assert_array_equal(values, complete[entity][:n], err_msg=entity)
        lengths[entity] = n
    return lengths


@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name)
def test_a_signalled_run_leaves_every_chunk_written(tmp_path: Path, complete_run, signum) -> None:
    trace = tmp_path / "peel.rrd"
    trace.write_bytes(b"stale bytes of an older run" * 1000)  # replaced when the run starts
    process = _run_until_chunks(trace, CHUNKS_BEFORE_SIGNAL)
    process.send_signal(signum)
    code = process.wait(timeout=30)
    if signum == signal.SIGKILL:
        assert code == -signal.SIGKILL
        _wait_until_finished(trace)  # the writer reads the pipe to its end and closes the file
    channels = read_trace(trace)
    lengths = _assert_prefix_of(channels, complete_run, CHUNKS_BEFORE_SIGNAL * CHUNK)
    if signum == signal.SIGKILL:
        assert not channels.cut and list(RrdReader(trace).stream())  # closed, with its footer
        (ticks,) = set(lengths.values())  # whole chunks only: the ones sent before the kill
        assert ticks % CHUNK == 0
        assert not [text for _, text in read_events(trace) if text.startswith("interrupted")]
        return
    assert code == 128 + signum
    assert not channels.cut
    assert list(RrdReader(trace).stream())  # closed: rerun's reader reads the whole file
    (ticks,) = set(lengths.values())  # the last, partial chunk too: every channel the same ticks
    assert (ticks, f"interrupted by {signum.name}") in read_events(trace)


def test_a_second_signal_while_stopping_leaves_the_chunks_written(tmp_path: Path, complete_run) -> None:
    trace = tmp_path / "peel.rrd"
    process = _run_until_chunks(trace, CHUNKS_BEFORE_SIGNAL)
    process.send_signal(signal.SIGTERM)
    process.send_signal(signal.SIGTERM)  # while the first one's chunk is being written, or after
    assert process.wait(timeout=30) == 128 + signal.SIGTERM
    _assert_prefix_of(read_trace(trace), complete_run, CHUNKS_BEFORE_SIGNAL * CHUNK)


@pytest.fixture(scope="module")
def one_second(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, np.ndarray]]:
    trace = tmp_path_factory.mktemp("second") / "peel.rrd"
    record: dict[str, np.ndarray] = {}
    run_session(load_session(PEEL), trace, duration=1.0, record=record)
    return trace, record


def test_a_complete_trace_is_chunks_that_read_back_as_one(one_second) -> None:
    trace, record = one_second
    channels = read_trace(trace)
    assert not channels.cut
    _assert_prefix_of(channels, record, round(1.0 / TICK_S))
    force_chunks = [
        c for c in RrdReader(trace).stream() if c.entity_path == "/tissue/force" and not c.is_static
    ]
    assert [c.num_rows for c in force_chunks] == [CHUNK] * round(1.0 / TICK_S / CHUNK)


@pytest.mark.parametrize("fraction", [0.5, 0.8])
def test_a_truncated_trace_reads_back_to_its_last_complete_chunk(
    tmp_path: Path, one_second, fraction
) -> None:
    trace, record = one_second
    data = trace.read_bytes()
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(RuntimeError):  # rerun's reader alone gives nothing of it
        list(RrdReader(cut).stream())
    channels = read_trace(cut)
    assert channels.cut
    lengths = _assert_prefix_of(channels, record, CHUNK)  # a whole chunk of every channel at least
    assert all(n % CHUNK == 0 for n in lengths.values()) and min(lengths.values()) < round(1.0 / TICK_S)


def test_a_new_run_replaces_a_stale_trace_when_it_starts(tmp_path: Path) -> None:
    trace = tmp_path / "t.rrd"
    stale = TraceRecorder(trace, 500, TICK_S, chunk_ticks=100)
    stale.channel("old/channel", 1)[:] = 1.0
    stale.close(100)
    recorder = TraceRecorder(trace, 500, TICK_S, chunk_ticks=100)
    assert b"old/channel" not in trace.read_bytes()  # before the new run writes a chunk, the old one is gone
    buffer = recorder.channel("new/channel", 2)
    for k in range(250):
        buffer[k % 100] = (k, -k)
        recorder.advance(k + 1)
    recorder.close(250)
    channels = read_trace(trace)
    assert set(channels) == {"new/channel"} and not channels.cut
    ticks, values = channels["new/channel"]
    np.testing.assert_array_equal(ticks, np.arange(250))
    np.testing.assert_array_equal(values, np.stack([np.arange(250), -np.arange(250)], axis=1))


def test_the_rings_hold_one_chunk_whatever_the_duration(tmp_path: Path) -> None:
    for ticks in (1_000, 3_600_000):  # a second, an hour
        recorder = TraceRecorder(tmp_path / f"{ticks}.rrd", ticks, TICK_S, chunk_ticks=CHUNK)
        assert recorder.channel("a", 3).shape == (CHUNK, 3)
        assert recorder.frame([("b", 2), ("c", 4)]).shape == (CHUNK, 6)
        recorder.close(0)
    with pytest.raises(ValueError, match="chunk_ticks"):
        TraceRecorder(tmp_path / "bad.rrd", 10, TICK_S, chunk_ticks=0)


def test_a_writer_that_dies_is_an_error_at_close_and_its_chunks_stay(tmp_path: Path) -> None:
    trace = tmp_path / "t.rrd"
    recorder = TraceRecorder(trace, 1000, TICK_S, chunk_ticks=100)
    buffer = recorder.channel("a", 1)
    for k in range(200):
        buffer[k % 100] = k
        recorder.advance(k + 1)
    _wait_for_ticks(trace, "a", 200)
    recorder.writer.process.kill()
    recorder.writer.process.wait()
    for k in range(200, 1000):  # the run goes on: no exception inside the loop
        buffer[k % 100] = k
        recorder.advance(k + 1)
    with pytest.raises(TraceWriteError, match="writer"):
        recorder.close(1000)
    ticks, values = read_trace(trace)["a"]
    assert read_trace(trace).cut and len(ticks) >= 200
    np.testing.assert_array_equal(values[:, 0], np.arange(len(ticks)))


def _wait_for_ticks(trace: Path, entity: str, ticks: int, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while True:
        try:
            if len(read_trace(trace).get(entity, ((),))[0]) >= ticks:
                return
        except (TraceReadError, OSError):
            pass
        if time.monotonic() > deadline:
            pytest.fail(f"{trace}: fewer than {ticks} ticks of {entity} after {timeout} s")
        time.sleep(0.05)


def _peel_with(tmp_path: Path, chunk: object) -> Path:
    text = PEEL.read_text().replace("session:\n", f"session:\n  trace_chunk_s: {chunk}\n", 1)
    path = tmp_path / "peel.yaml"
    path.write_text(text)
    return path


def test_the_chunk_period_is_a_session_key(tmp_path: Path) -> None:
    config = load_session(_peel_with(tmp_path, 0.1))
    assert config.trace_chunk_ticks == 100
    trace = tmp_path / "peel.rrd"
    run_session(config, trace, duration=0.45)
    rows = [
        c.num_rows for c in RrdReader(trace).stream() if c.entity_path == "/tissue/force" and not c.is_static
    ]
    assert rows == [100, 100, 100, 100, 50]


@pytest.mark.parametrize("chunk", [0, -0.25, 0.0005, 10.5, "'fast'", ".inf"])
def test_a_bad_chunk_period_is_refused(tmp_path: Path, chunk) -> None:
    with pytest.raises(ConfigError) as error:
        load_session(_peel_with(tmp_path, chunk))
    assert error.value.key == "session.trace_chunk_s" and str(tmp_path) in str(error.value)


def test_a_long_run_is_written_without_a_footer_and_still_reads_as_closed(tmp_path: Path) -> None:
    """Past FOOTER_MAX_WRITES chunks the file has no footer (rerun's manifest would grow the
    writer's memory with every chunk); the writer's last message says it closed the file, and
    a cut copy still reads as cut."""
    trace = tmp_path / "long.rrd"
    writes = FOOTER_MAX_WRITES + 1
    recorder = TraceRecorder(trace, writes * 2, TICK_S, chunk_ticks=2)
    assert not recorder.footer
    ring = recorder.channel("a", 1)
    for k in range(600):
        ring[k % 2] = k
        recorder.advance(k + 1)
    recorder.close(600)
    assert not complete_prefix(trace).finished  # no End message and footer
    channels = read_trace(trace)
    assert not channels.cut
    np.testing.assert_array_equal(channels["a"][1][:, 0], np.arange(600))
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(trace.read_bytes()[: trace.stat().st_size // 2])
    channels = read_trace(cut)
    assert channels.cut and 0 < len(channels["a"][0]) < 600
    np.testing.assert_array_equal(channels["a"][1][:, 0], np.arange(len(channels["a"][0])))
    short = TraceRecorder(tmp_path / "short.rrd", FOOTER_MAX_WRITES * 2, TICK_S, chunk_ticks=2)
    assert short.footer
    short.close(0)


def test_the_writer_derives_the_distance_to_a_path_as_the_reference_does(tmp_path: Path) -> None:
    from core.polyline import distance_to_polyline
    from teleop.trace_derived import Output, PathDistance

    rng = np.random.default_rng(3)
    wires = [np.cumsum(rng.normal(0.0, 1e-3, (40, 3)), axis=0), rng.normal(0.0, 5e-3, (7, 3))]
    outputs = (Output("task/path_distance", 1.0, ("m",)), Output("plots/path/distance_mm", 1e3, ("mm",)))
    ticks, chunk = 1000, 300  # three chunks and a part of one
    recorder = TraceRecorder(tmp_path / "t.rrd", ticks, TICK_S, chunk_ticks=chunk)
    tips = rng.normal(0.0, 5e-3, (ticks, 3))
    tips[17] = np.nan  # a missing row: NaN, as the polyline's reference gives
    ring = recorder.channel("tip/position", 3)
    recorder.writer_channel(PathDistance.of("tip/position", wires, outputs))
    for k in range(ticks):
        ring[k % chunk] = tips[k]
        recorder.advance(k + 1)
    recorder.close(ticks)
    channels = read_trace(tmp_path / "t.rrd")
    expected = np.minimum(*(distance_to_polyline(tips, wire) for wire in wires))
    found_ticks, found = channels["task/path_distance"]
    np.testing.assert_array_equal(found_ticks, np.arange(ticks))
    np.testing.assert_allclose(found[:, 0], expected, rtol=0, atol=1e-15)
    assert np.isnan(found[17, 0])
    np.testing.assert_array_equal(channels["plots/path/distance_mm"][1], found * 1e3)
    assert "task/path_distance" not in recorder.channels  # in the file, not in the rings


def test_a_writer_channel_needs_a_source_of_every_tick(tmp_path: Path) -> None:
    from teleop.trace_derived import Output, PathDistance

    recorder = TraceRecorder(tmp_path / "t.rrd", 100, TICK_S, chunk_ticks=10)
    recorder.channel("slow", 3, every=5)
    derivation = PathDistance.of("slow", [np.eye(3)], (Output("d", 1.0, ("m",)),))
    with pytest.raises(ValueError, match="'slow': expected a channel of every tick"):
        recorder.writer_channel(derivation)
    with pytest.raises(ValueError, match="polyline"):
        PathDistance.of("slow", [np.ones((3, 3))], (Output("d", 1.0, ("m",)),))
    recorder.close(0)


def test_a_channel_may_not_take_the_name_of_one_the_writer_derives(tmp_path: Path) -> None:
    # Declared after the writer channel, it was accepted, and the writer failed at close.
    from teleop.trace_derived import Output, PathDistance

    recorder = TraceRecorder(tmp_path / "t.rrd", 100, TICK_S, chunk_ticks=10)
    recorder.channel("tip/position", 3)
    recorder.writer_channel(PathDistance.of("tip/position", [np.eye(3)], (Output("d", 1.0, ("m",)),)))
    with pytest.raises(ValueError, match="'d': already a channel the writer derives"):
        recorder.channel("d", 1)
    recorder.close(0)
