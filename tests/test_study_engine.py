"""`teleop study` (teleop/study/, docs/studies.md): rows written as trials finish, resumed after a
SIGKILL without rerunning finished trials, the Ray executor's rows and traces identical to the
process pool's, a failed trial a row, and the usage errors (exit 2). Trials are 0.2 s sessions."""

from __future__ import annotations

import io
import json
import math
import os
import signal
import subprocess
import sys
import time
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np
import pytest

from teleop.cli import EXIT_OK, EXIT_USAGE, main
from teleop.study.config import load_study
from teleop.study.executor import Executor
from teleop.study.results import Results
from teleop.study.runner import ExecutorFailedError, parse_seeds, run_study
from teleop.study.trial import expand_trials, run_trial
from teleop.trace import read_trace

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "sessions" / "skull_path_tracing.yaml"
METRICS = ("path_error_mean_m", "completion_s")
WALL_TIME = {"controller/solve_us"}  # the solver's wall time (tests/test_determinism.py): not the run's


def study_file(
    tmp_path: Path, trials: int = 2, name: str = "tiny", stiffness: float = 150.0, duration: float = 0.2
) -> Path:
    """A study of `trials` trials of `duration` s: one condition, seeds 1..trials."""
    path = tmp_path / f"{name}.yaml"
    path.write_text(
        f"study: {{name: {name}, base: {BASE}, duration: {duration}, trials: {trials}}}\n"
        f"conditions:\n  guided: {{set: {{operator.hand.stiffness: {stiffness}}}}}\n"
        f"metrics: [{', '.join(METRICS)}]\n"
    )
    return path


def test_seeds_parse_ranges_and_lists() -> None:
    assert parse_seeds("1-5,9") == (1, 2, 3, 4, 5, 9)
    assert parse_seeds(" 3 ") == (3,)


@pytest.mark.parametrize("text", ["1-", "a", "5-1", "1,1", "1;2", ""])
def test_bad_seeds_are_a_usage_error(tmp_path: Path, capsys, text: str) -> None:
    assert (
        main(["study", str(study_file(tmp_path)), "--seeds", text, "--out", str(tmp_path / "o")])
        == EXIT_USAGE
    )
    assert f"ERROR --seeds {text!r}: " in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # refused before anything was written


def test_an_unreachable_ray_address_is_a_usage_error(tmp_path: Path, capsys) -> None:
    import ray  # noqa: F401  (in the dev extra: a missing Ray fails this test, never skips it)

    out = tmp_path / "o"
    code = main(
        [
            "study",
            str(study_file(tmp_path)),
            "--executor",
            "ray",
            "--ray-address",
            "127.0.0.1:1",
            "--out",
            str(out),
        ]
    )
    assert code == EXIT_USAGE
    assert "ERROR --ray-address 127.0.0.1:1: no Ray cluster answers there" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    ("out", "expected"),
    [
        ("file", "{out}: it is a file, expected a folder"),
        ("file/o", "{out}: {tmp}/file is a file, expected a folder"),
        ("/proc/vfteleop-out", "{out}: cannot create the folder {out}/trials (No such file or directory)"),
    ],
)
def test_an_out_that_is_not_a_folder_is_a_usage_error(
    tmp_path: Path, capsys, out: str, expected: str
) -> None:
    (tmp_path / "file").write_text("")
    target = tmp_path / out
    code = main(["study", str(study_file(tmp_path)), "--out", str(target), "--workers", "1"])
    assert code == EXIT_USAGE
    assert capsys.readouterr().err == f"ERROR --out {expected.format(out=target, tmp=tmp_path)}\n"


def test_a_config_error_names_the_study_file(tmp_path: Path, capsys) -> None:
    path = study_file(tmp_path)
    path.write_text(path.read_text().replace("operator.hand.stiffness", "operator.hand.stifness"))
    assert main(["study", str(path), "--out", str(tmp_path / "o")]) == 1
    assert f"ERROR {path}: conditions.guided: set: operator.hand.stifness: " in capsys.readouterr().err


def test_a_foreign_results_folder_is_refused_unless_forced(tmp_path: Path, capsys) -> None:
    out = tmp_path / "o"
    other = load_study(study_file(tmp_path, trials=1, name="other", stiffness=140.0))
    (trial,) = expand_trials(other)
    row = {"study": "other", "condition": "guided", "subject": None, "seed": 1, "trial_key": trial.key,
           "status": "ok", "message": None, "wall_s": 1.0, "trace": None, "path_error_mean_m": 0.001, "completion_s": 2.0}  # fmt: skip
    foreign = Results(out, other).write(row)
    path = study_file(tmp_path, trials=1)
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--json"]) == EXIT_USAGE
    error = capsys.readouterr().err
    assert f"ERROR {out}: holds 1 trial(s) not of study tiny ({path}), e.g. {foreign.name}" in error
    assert foreign.is_file()
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--json", "--force"]) == EXIT_OK
    summary = json.loads(capsys.readouterr().out)
    assert (summary["rows"], summary["ran"], summary["failed"]) == (1, 1, 0)
    assert not foreign.exists()
    (ours,) = expand_trials(load_study(path))
    assert sorted(p.name for p in (out / "trials").iterdir()) == [f"{ours.key}.parquet"]
    assert json.loads((out / "study.json").read_text()) == {
        "name": "tiny",
        "file": str(path),
        "keys": [ours.key],
    }


def _cli(*arguments: str) -> list[str]:
    return [sys.executable, "-m", "teleop.cli", "study", *arguments]


def test_a_killed_study_resumes_without_rerunning_finished_trials(tmp_path: Path) -> None:
    path, out = study_file(tmp_path, trials=3), tmp_path / "o"
    trials = out / "trials"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    # its own process group: the kill reaches the pool's workers too, as a killed terminal's would
    run = subprocess.Popen(_cli(str(path), "--out", str(out), "--workers", "1"), env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not list(trials.glob("*.parquet")) and run.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        os.killpg(run.pid, signal.SIGKILL)
        run.wait()
    finished = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in trials.glob("*.parquet")}
    assert 1 <= len(finished) < 3
    again = subprocess.run(_cli(str(path), "--out", str(out), "--workers", "1", "--json"), env=env,
                           capture_output=True, text=True, timeout=300, check=True)  # fmt: skip
    summary = json.loads(again.stdout)
    assert (summary["rows"], summary["skipped"], summary["ran"]) == (3, len(finished), 3 - len(finished))
    assert len(list(trials.glob("*.parquet"))) == 3
    for file, (data, mtime) in finished.items():
        assert (file.read_bytes(), file.stat().st_mtime_ns) == (data, mtime)  # not rewritten
    assert not list(trials.glob("*.tmp"))


def _same(a: object, b: object) -> bool:
    """Equal, NaN equal to NaN."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def test_ray_gives_the_rows_and_traces_of_the_process_pool(tmp_path: Path) -> None:
    import ray  # noqa: F401  (in the dev extra: a missing Ray fails this test, never skips it)

    # 0.5 s: past the first 0.3 s hold, so that the path error has traced ticks to measure
    study = load_study(study_file(tmp_path, trials=2, duration=0.5))
    local = run_study(study, tmp_path / "local", workers=1, trace_every=1, progress=False)
    remote = run_study(study, tmp_path / "ray", workers=2, executor="ray", trace_every=1, progress=False)
    assert (local.ran, remote.ran, local.failed, remote.failed) == (2, 2, 0, 0)
    by_key = {row["trial_key"]: row for row in remote.rows}
    assert sorted(by_key) == sorted(row["trial_key"] for row in local.rows)
    for row in local.rows:
        other = by_key[row["trial_key"]]
        for metric in METRICS:
            assert _same(row[metric], other[metric]), metric
        # the runs themselves, bit for bit: every channel of the two traces
        mine, theirs = read_trace(row["trace"]), read_trace(other["trace"])
        assert sorted(mine) == sorted(theirs) and mine
        for entity, (ticks, values) in mine.items():
            if entity in WALL_TIME:
                continue
            assert np.array_equal(ticks, theirs[entity][0])
            assert np.array_equal(values, theirs[entity][1], equal_nan=True), entity


def test_a_failed_trial_is_a_row_with_its_message(tmp_path: Path, monkeypatch) -> None:
    import teleop.session.runner

    (trial, _) = expand_trials(load_study(study_file(tmp_path, trials=2)))

    def explode(config, trace, **options):
        raise RuntimeError("the physics diverged")

    monkeypatch.setattr(teleop.session.runner, "run_session", explode)
    row = run_trial(trial, None, METRICS)
    assert (row["status"], row["message"]) == ("error", "RuntimeError: the physics diverged")
    assert (row["condition"], row["seed"], row["trial_key"], row["trace"]) == ("guided", 1, trial.key, None)
    assert all(math.isnan(row[m]) for m in METRICS) and row["wall_s"] >= 0.0


def test_a_trial_whose_session_is_refused_is_a_row_too(tmp_path: Path) -> None:
    (trial, _) = expand_trials(load_study(study_file(tmp_path, trials=2)))
    broken = {**trial.document, "operator": {}}  # no script: the session reader refuses it
    row = run_trial(type(trial)(**{**trial.__dict__, "document": broken}), None, METRICS)
    assert row["status"] == "error"
    assert row["message"].startswith(f"ConfigError: {BASE}: operator.script: got None")


class _Scripted(Executor):
    """Yields made-up rows for the first `rows` trials (no session runs), then fails as a pool
    whose worker was killed does."""

    def __init__(self, rows: int, fail: bool, status: str = "ok") -> None:
        self.rows, self.fail, self.status = rows, fail, status
        self.seen: list[str] = []

    def map_unordered(self, fn, items, died=None):
        for trial, _trace, metrics in list(items)[: self.rows]:
            self.seen.append(trial.key)
            yield {"study": trial.study, "condition": trial.condition, "subject": trial.subject,
                   "seed": trial.seed, "trial_key": trial.key, "status": self.status, "message": None,
                   "wall_s": 0.0, "trace": None, **trial.levels, **dict.fromkeys(metrics, 1.0)}  # fmt: skip
        if self.fail:
            raise BrokenProcessPool("a child process terminated abruptly")


def test_a_failed_executor_keeps_the_finished_rows(tmp_path: Path) -> None:
    study = load_study(study_file(tmp_path, trials=3))
    keys = [trial.key for trial in expand_trials(study)]
    with pytest.raises(ExecutorFailedError, match=r"after 1 of 3 trials \(BrokenProcessPool: a child"):
        run_study(study, tmp_path / "o", workers=1, executor=_Scripted(1, fail=True), progress=False)
    assert sorted(p.name for p in (tmp_path / "o" / "trials").iterdir()) == [f"{keys[0]}.parquet"]
    rest = _Scripted(2, fail=False)
    result = run_study(study, tmp_path / "o", workers=1, executor=rest, progress=False)
    assert rest.seen == keys[1:] and (result.ran, result.skipped) == (2, 1)
    assert [row["trial_key"] for row in result.rows] == keys


def test_check_validates_a_study_file(tmp_path: Path, capsys) -> None:
    path = study_file(tmp_path)
    assert main(["check", str(path)]) == EXIT_OK
    path.write_text(path.read_text().replace("operator.hand.stiffness", "operator.hand.stifness"))
    assert main(["check", str(path)]) == 1
    assert f"ERROR {path}: conditions.guided: set: operator.hand.stifness: " in capsys.readouterr().out


def test_check_refuses_a_yaml_timestamp_without_a_traceback(tmp_path: Path, capsys) -> None:
    path = study_file(tmp_path)
    path.write_text(
        path.read_text().replace("{operator.hand.stiffness: 150.0}", "{session.name: 2026-01-01}")
    )
    assert main(["check", str(path)]) == 1
    assert f"ERROR {path}: conditions.guided: set: session.name: got " in capsys.readouterr().out


class _Stream(io.StringIO):
    def __init__(self, tty: bool) -> None:
        super().__init__()
        self.tty = tty

    def isatty(self) -> bool:
        return self.tty


@pytest.mark.parametrize("tty", [True, False])
def test_the_progress_bar_counts_trials_with_elapsed_and_eta(monkeypatch, tty: bool) -> None:
    import teleop.study.progress as progress

    now = iter([100.0, 110.0, 130.0])  # the start, then two trials done at +10 s and +30 s
    monkeypatch.setattr(progress.time, "perf_counter", lambda: next(now))
    stream = _Stream(tty)
    bar = progress.Progress(5, skipped=1, stream=stream)  # one trial found done: not in the rate
    bar.advance()  # 1 run in 10 s, 3 to go: ETA 30 s
    bar.advance(failed=True)  # 2 run in 30 s, 2 to go: ETA 30 s
    bar.close()
    first = f"[{'#' * 12}{'.' * 18}] trials 2/5  elapsed 0:10  ETA 0:30"
    second = f"[{'#' * 18}{'.' * 12}] trials 3/5, 1 failed  elapsed 0:30  ETA 0:30"
    assert stream.getvalue() == (f"\r{first}\r{second}\n" if tty else f"{first}\n{second}\n")
    assert progress.clock(3725.0) == "1:02:05" and progress.clock(float("nan")) == "--:--"


def test_a_renamed_condition_keeps_its_rows_under_the_new_name(tmp_path: Path) -> None:
    path = study_file(tmp_path, trials=2)
    run_study(load_study(path), tmp_path / "o", workers=1, executor=_Scripted(2, fail=False), progress=False)
    path.write_text(path.read_text().replace("guided:", "wired:"))
    renamed = load_study(path)
    result = run_study(renamed, tmp_path / "o", workers=1, executor=_Scripted(0, fail=False), progress=False)
    assert (result.ran, result.skipped) == (0, 2)
    assert [row["condition"] for row in result.rows] == ["wired", "wired"]


def test_a_renamed_level_keeps_its_rows_under_the_new_name(tmp_path: Path) -> None:
    path = tmp_path / "f.yaml"
    path.write_text(
        f"study: {{name: f, base: {BASE}, duration: 0.2, trials: 1}}\n"
        "factors:\n  hand: {soft: {set: {operator.hand.stiffness: 140.0}}, stiff: {}}\n"
        f"metrics: [{', '.join(METRICS)}]\n"
    )
    run_study(load_study(path), tmp_path / "o", workers=1, executor=_Scripted(2, fail=False), progress=False)
    path.write_text(path.read_text().replace("soft:", "gentle:"))
    result = run_study(
        load_study(path), tmp_path / "o", workers=1, executor=_Scripted(0, fail=False), progress=False
    )
    assert result.ran == 0
    assert [(row["condition"], row["hand"]) for row in result.rows] == [
        ("hand=gentle", "gentle"),
        ("hand=stiff", "stiff"),
    ]


def test_error_rows_are_retried_on_the_next_run(tmp_path: Path, capsys) -> None:
    study = load_study(study_file(tmp_path, trials=2))
    first = run_study(study, tmp_path / "o", workers=1, executor=_Scripted(2, False, "error"), progress=False)
    assert first.failed == 2
    again = _Scripted(2, fail=False)
    result = run_study(study, tmp_path / "o", workers=1, executor=again, progress=False, log=print)
    assert (result.ran, result.failed, len(again.seen)) == (2, 0, 2)
    assert [row["status"] for row in result.rows] == ["ok", "ok"]
    assert capsys.readouterr().out == "retrying 2 failed trials\n"


def test_rows_without_a_new_metric_run_again(tmp_path: Path, capsys) -> None:
    path = study_file(tmp_path, trials=2)
    run_study(load_study(path), tmp_path / "o", workers=1, executor=_Scripted(2, fail=False), progress=False)
    path.write_text(path.read_text().replace("completion_s]", "completion_s, tears]"))
    again = _Scripted(2, fail=False)
    result = run_study(load_study(path), tmp_path / "o", workers=1, executor=again, progress=False, log=print)
    assert (result.ran, len(again.seen)) == (2, 2)
    assert [row["tears"] for row in result.rows] == [1.0, 1.0]
    assert capsys.readouterr().out == (
        "rerunning 2 trials whose rows lack a metric of the study or cannot be read\n"
    )


def _row_or_die(trial, trace_path, metrics):
    """A made-up row (no session runs), except that seed 2 kills its own worker process."""
    if trial.seed == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return {"study": trial.study, "condition": trial.condition, "subject": trial.subject,
            "seed": trial.seed, "trial_key": trial.key, "status": "ok", "message": None,
            "wall_s": 0.0, "trace": None, **dict.fromkeys(metrics, 1.0)}  # fmt: skip


def test_a_trial_that_kills_its_worker_is_an_error_row(tmp_path: Path, monkeypatch) -> None:
    import teleop.study.runner

    monkeypatch.setattr(teleop.study.runner, "run_trial", _row_or_die)
    study = load_study(study_file(tmp_path, trials=4))
    result = run_study(study, tmp_path / "o", workers=2, progress=False)
    assert (result.ran, result.failed) == (4, 1)
    by_seed = {row["seed"]: row for row in result.rows}
    assert [by_seed[seed]["status"] for seed in (1, 2, 3, 4)] == ["ok", "error", "ok", "ok"]
    assert by_seed[2]["message"] == "the trial's worker process died (signal SIGKILL)"
    assert math.isnan(by_seed[2]["completion_s"]) and by_seed[1]["completion_s"] == 1.0


def test_a_ray_task_whose_worker_dies_is_an_error_row(tmp_path: Path, monkeypatch) -> None:
    import ray  # noqa: F401  (in the dev extra: a missing Ray fails this test, never skips it)

    from teleop.study.executor import RayExecutor
    from teleop.study.trial import worker_died

    # Ray's workers import _row_or_die from this module: its folder on their path
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT / "tests"), os.environ.get("PYTHONPATH", "")]))
    trials = expand_trials(load_study(study_file(tmp_path, trials=3)))
    work = [(trial, None, METRICS) for trial in trials]
    rows = list(RayExecutor(None, 2).map_unordered(_row_or_die, work, died=worker_died))
    by_seed = {row["seed"]: row for row in rows}
    assert [by_seed[seed]["status"] for seed in (1, 2, 3)] == ["ok", "error", "ok"]
    assert by_seed[2]["message"] == "the trial's worker process died (Ray: WorkerCrashedError)"


def test_a_trial_without_limiting_is_still_held_to_the_files_limit(tmp_path: Path, monkeypatch) -> None:
    import teleop.session.runner

    peel = ROOT / "configs" / "sessions" / "membrane_peel.yaml"
    path = tmp_path / "peel.yaml"
    path.write_text(
        f"study: {{name: peel, base: {peel}, duration: 0.3, trials: 1}}\n"
        "conditions: {limited: {}, unlimited: {limiting: false}}\nmetrics: [peak_tissue_force_n]\n"
    )
    limited, unlimited = expand_trials(load_study(path))
    assert (limited.limit, unlimited.limit) == (True, False)
    runs: list[tuple[bool, dict]] = []
    real = teleop.session.runner.run_session

    def spy(config, trace, **options):
        runs.append((options["limit"], summary := real(config, trace, **options)))
        return summary

    monkeypatch.setattr(teleop.session.runner, "run_session", spy)
    row = run_trial(unlimited, str(tmp_path / "unlimited.rrd"), ("peak_tissue_force_n",))
    assert row["status"] == "ok"
    ((limit, summary),) = runs
    assert limit is False and summary["tip_force_limit_n"] is None  # the run was not limited
    ticks, values = read_trace(row["trace"])["scaling/force_limit"]
    assert ticks.size > 0 and np.all(values == 0.007)  # but held to membrane_peel's f_max


def test_limiting_false_needs_a_session_with_a_limit(tmp_path: Path) -> None:
    path = study_file(tmp_path)
    path.write_text(path.read_text().replace("{set: {operator.hand.stiffness: 150.0}}", "{limiting: false}"))
    from core.config import ConfigError

    with pytest.raises(ConfigError) as caught:
        load_study(path)
    assert str(caught.value) == (
        f"{path}: conditions.guided: limiting: got False, expected a session with a tip-force limit"
        " (scaling.limit) to run without it"
    )


@pytest.mark.parametrize(
    ("missing", "module"),
    [
        ("teleop.study.metrics", "teleop.study.trial"),
        ("teleop.study.metrics", "teleop.study.config"),
        ("teleop.study.report", "teleop.study.runner"),
    ],
)
def test_a_missing_analysis_module_fails_the_engine_loudly(missing: str, module: str) -> None:
    # no stand-in that would give every metric NaN, or skip the report, in silence
    code = f"import sys; sys.modules[{missing!r}] = None; import {module}"
    run = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONPATH": str(ROOT)},
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert run.returncode == 1
    assert (
        run.stderr.rstrip().splitlines()[-1]
        == f"ModuleNotFoundError: import of {missing} halted; None in sys.modules"
    )


def test_a_large_seed_range_parses() -> None:
    assert parse_seeds("0-99999,100000") == tuple(range(100_001))
    with pytest.raises(ValueError, match="seed 5 is given twice"):
        parse_seeds("0-99999,5")


def test_atomic_writes_leave_the_whole_file_and_no_temporary(tmp_path: Path) -> None:
    from teleop.study.results import atomic_write_bytes, atomic_write_text

    target = tmp_path / "a" / "b.json"
    assert atomic_write_text(target, "{}") == target
    atomic_write_bytes(target, b"[1]")
    assert target.read_bytes() == b"[1]" and sorted(p.name for p in target.parent.iterdir()) == ["b.json"]


ORPHAN = """
import os, sys, time
from teleop.study.executor import LocalExecutor

def hang(path):
    with open(path, "w") as handle:
        handle.write(str(os.getpid()))
    time.sleep(120)

if __name__ == "__main__":
    for _ in LocalExecutor(1).map_unordered(hang, [(sys.argv[1],)]):
        pass
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead too (its parent, init here, has not reaped it yet)
    stat = Path(f"/proc/{pid}/stat")
    return not (stat.is_file() and stat.read_text().rsplit(")", 1)[1].split()[0] == "Z")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_pool_workers_die_with_a_killed_parent(tmp_path: Path) -> None:
    script, marker = tmp_path / "orphan.py", tmp_path / "worker.pid"
    script.write_text(ORPHAN)
    parent = subprocess.Popen(
        [sys.executable, str(script), str(marker)], env={**os.environ, "PYTHONPATH": str(ROOT)}
    )
    try:
        deadline = time.monotonic() + 120
        while not (marker.is_file() and marker.read_text()) and time.monotonic() < deadline:
            time.sleep(0.05)
        worker = int(marker.read_text())
    finally:
        parent.kill()  # SIGKILL: no cleanup of its own runs
        parent.wait()
    deadline = time.monotonic() + 30
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(worker)


def test_a_directory_as_the_study_says_it_is_a_directory(tmp_path: Path, capsys) -> None:
    assert main(["study", str(tmp_path)]) == 1
    assert capsys.readouterr().err.startswith(
        f"ERROR {tmp_path}: is a directory and no shipped config of that name"
    )


def test_a_truncated_row_runs_again(tmp_path: Path, capsys) -> None:
    study = load_study(study_file(tmp_path, trials=1))
    run_study(study, tmp_path / "o", workers=1, executor=_Scripted(1, fail=False), progress=False)
    (row,) = (tmp_path / "o" / "trials").iterdir()
    row.write_bytes(row.read_bytes()[:20])  # not a Parquet file any more
    again = _Scripted(1, fail=False)
    result = run_study(study, tmp_path / "o", workers=1, executor=again, progress=False, log=print)
    assert (result.ran, [r["status"] for r in result.rows]) == (1, ["ok"])
    assert capsys.readouterr().out.startswith("rerunning 1 trials whose rows lack")


def test_the_command_says_it_retries_failed_trials(tmp_path: Path, capsys) -> None:
    path, out = study_file(tmp_path, trials=1), tmp_path / "o"
    (trial,) = expand_trials(load_study(path))
    row = {"study": "tiny", "condition": "guided", "subject": None, "seed": 1, "trial_key": trial.key,
           "status": "error", "message": "RuntimeError: once", "wall_s": 1.0, "trace": None,
           **dict.fromkeys(METRICS, math.nan)}  # fmt: skip
    Results(out, load_study(path)).write(row)
    assert main(["study", str(path), "--out", str(out), "--workers", "1"]) == EXIT_OK
    assert "retrying 1 failed trials\n" in capsys.readouterr().err
    assert Results(out, load_study(path)).status(trial.key) == "ok"
