"""A study's trial writes its trace in its own process (`writer_in_process`): the same file as a
writer process writes (every channel, event and the session's name), a writer's failure raised
at close and never in the loop, and outside the context the writer process as before
(docs/studies.md, "Throughput"; docs/traces.md, "Who writes the file")."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import teleop.trace_process as trace_process
from teleop.session import load_session, run_session
from teleop.session.config import TICK_S
from teleop.trace import TraceRecorder, TraceWriteError, read_events, read_session_name, read_trace
from teleop.trace_process import InProcessWriter, WriterProcess, start_writer, writer_in_process

ROOT = Path(__file__).resolve().parents[1]
SKULL = ROOT / "configs" / "sessions" / "skull_path_tracing.yaml"
WALL_CLOCK = {"controller/solve_us"}  # differs run to run: not compared


def test_a_trace_written_in_process_is_the_file_a_writer_process_writes(tmp_path: Path) -> None:
    """The skull (its scene, and the path distance the writer derives): the same channels, bit
    for bit, the same events and name; no writer process is started in the context."""
    config = load_session(SKULL)
    apart = run_session(config, tmp_path / "process.rrd", duration=0.6)
    with writer_in_process():
        inside = run_session(config, tmp_path / "inside.rrd", duration=0.6)
    assert inside["trace_writer"]["peak_rss_mb"] == 0.0  # its memory is the run's own
    assert inside["trace_writer"]["cpu_s"] > 0.0 and apart["trace_writer"]["cpu_s"] > 0.0
    ours, theirs = read_trace(tmp_path / "inside.rrd"), read_trace(tmp_path / "process.rrd")
    assert not ours.cut and ours.keys() == theirs.keys()
    assert "task/path_distance" in ours
    for entity in ours.keys() - WALL_CLOCK:
        np.testing.assert_array_equal(ours[entity][0], theirs[entity][0], err_msg=entity)
        np.testing.assert_array_equal(ours[entity][1], theirs[entity][1], err_msg=entity)
    assert read_events(tmp_path / "inside.rrd") == read_events(tmp_path / "process.rrd")
    assert read_session_name(tmp_path / "inside.rrd") == read_session_name(tmp_path / "process.rrd")


def test_the_context_chooses_the_writer_and_is_undone_on_leaving(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError), writer_in_process():
        writer = start_writer(tmp_path / "a.rrd", None, TICK_S)
        assert isinstance(writer, InProcessWriter)
        writer.close()
        raise RuntimeError("leaving by an exception")
    writer = start_writer(tmp_path / "b.rrd", None, TICK_S)
    assert isinstance(writer, WriterProcess)
    writer.close()


def test_an_in_process_writer_that_fails_is_an_error_at_close_and_its_chunks_stay(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    trace = tmp_path / "t.rrd"
    with writer_in_process():
        recorder = TraceRecorder(trace, 1000, TICK_S, chunk_ticks=100)
    buffer = recorder.channel("a", 1)
    for k in range(200):
        buffer[k % 100] = k
        recorder.advance(k + 1)

    def full(payload: bytes) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(recorder.writer.writer, "chunk", full)
    for k in range(200, 1000):  # the run goes on: no exception inside the loop
        buffer[k % 100] = k
        recorder.advance(k + 1)
    with pytest.raises(TraceWriteError, match="No space left"):
        recorder.close(1000)
    ticks, values = read_trace(trace)["a"]
    np.testing.assert_array_equal(ticks, np.arange(200))
    np.testing.assert_array_equal(values[:, 0], np.arange(200))


def test_a_trial_starts_no_writer_process(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from teleop.study.config import load_study
    from teleop.study.trial import expand_trials, run_trial

    def refused(*args, **kwargs):
        raise AssertionError("a trial started a writer process")

    monkeypatch.setattr(trace_process, "WriterProcess", refused)
    study = tmp_path / "s.yaml"
    study.write_text(
        f"study: {{name: s, base: {SKULL}, duration: 0.5, trials: 1}}\n"
        "conditions: {guided: {}}\nmetrics: [path_error_mean_m]\n"
    )
    (trial,) = expand_trials(load_study(study))
    row = run_trial(trial, str(tmp_path / "kept.rrd"), ("path_error_mean_m",))
    assert row["status"] == "ok", row["message"]
    assert np.isfinite(row["path_error_mean_m"])
    assert not read_trace(tmp_path / "kept.rrd").cut
