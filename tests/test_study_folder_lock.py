"""One study run per results folder (teleop/study/folder_lock.py): while a run holds DIR, a
second `teleop study --out DIR` is refused at once, a usage error naming the holder, and runs no
trial; once the first ends, the folder is free again (the lock goes with its holder)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from teleop.cli import EXIT_USAGE, main
from teleop.study.folder_lock import LOCK_NAME, FolderBusyError, exclusive
from teleop.study.results import ResultsFolderError

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "sessions" / "skull_path_tracing.yaml"


def test_a_second_run_into_a_held_folder_is_refused_and_runs_nothing(tmp_path: Path, capsys) -> None:
    study = tmp_path / "tiny.yaml"
    study.write_text(
        f"study: {{name: tiny, base: {BASE}, duration: 0.2, trials: 1}}\n"
        "conditions:\n  guided: {set: {operator.hand.stiffness: 150.0}}\n"
        "metrics: [completion_s]\n"
    )
    out = tmp_path / "o"
    with exclusive(out):
        assert (out / LOCK_NAME).read_text() == f"pid {os.getpid()}\n"
        assert main(["study", str(study), "--out", str(out), "--workers", "1"]) == EXIT_USAGE
        error = capsys.readouterr().err
        assert f"--out {out}: another teleop study is running into it (pid {os.getpid()})" in error
        assert not (out / "trials").exists()  # refused before it claimed the folder
        with pytest.raises(FolderBusyError), exclusive(out):
            pass
    with exclusive(out):  # released with its holder's block
        pass


def test_a_folder_whose_lock_cannot_be_opened_is_refused_not_run_unguarded(tmp_path: Path) -> None:
    out = tmp_path / "o"
    (out / LOCK_NAME).mkdir(parents=True)  # the lock's name taken by a folder: open() fails
    with pytest.raises(ResultsFolderError, match=f"--out {out}: cannot open its lock"), exclusive(out):
        pass
