"""A study's results folder (docs/studies.md, "Outputs", "Resume"): each finished trial's row
as its own Parquet file, `DIR/trials/<trial key>.parquet`, written to a temporary name and
renamed (`os.replace`: atomic), so a study killed at any point leaves only whole rows, and
running it again runs only the trials without one. `DIR/study.json` names the study. A folder
holding rows of another study (keys this study does not give its trials) is refused unless
forced: its rows would be read as this study's, or overwritten."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from teleop.study.config import StudyConfig
from teleop.study.trial import Trial, trial_key

SUFFIX = ".parquet"
_TEMP = ".tmp"  # a row being written: never read, removed by the next run


class ForeignResultsError(RuntimeError):
    """The results folder holds trials of another study (or of another version of this one)."""


class ResultsFolderError(RuntimeError):
    """The results folder (`--out`) is not a folder, or cannot be created."""


def row_schema(factors: Sequence[str], metrics: Sequence[str]) -> pa.Schema:
    """The columns of a row (docs/studies.md): the trial's, one string per factor, one double
    per metric."""
    fields = [
        ("study", pa.string()), ("condition", pa.string()), ("subject", pa.int64()),
        ("seed", pa.int64()), ("trial_key", pa.string()), ("status", pa.string()),
        ("message", pa.string()), ("wall_s", pa.float64()), ("trace", pa.string()),
    ]  # fmt: skip
    fields += [(name, pa.string()) for name in factors]
    fields += [(name, pa.float64()) for name in metrics]
    return pa.schema(fields)


class Results:
    """The folder `out` of `study`'s results."""

    def __init__(self, out: str | Path, study: StudyConfig) -> None:
        self.out = Path(out)
        self.trials = self.out / "trials"
        self.study = study
        self.schema = row_schema(study.factors, study.metrics)

    def path(self, key: str) -> Path:
        return self.trials / f"{key}{SUFFIX}"

    def present(self) -> set[str]:
        """The keys with a row file, finished or not (an error row, a row of fewer metrics)."""
        if not self.trials.is_dir():
            return set()
        return {p.name.removesuffix(SUFFIX) for p in self.trials.glob(f"*{SUFFIX}")}

    def done(self) -> set[str]:
        """The keys whose row is finished: status "ok" and a column for every metric of the
        study. An error row, or a row written before a metric was added to the study (no column
        for it: its n would be 0, silently), is not done: its trial runs again."""
        return {key for key in self.present() if self._complete(key)}

    def _complete(self, key: str) -> bool:
        if self.status(key) != "ok":
            return False  # an error row, or an unreadable one: run again, its file replaced
        try:
            names = set(pq.read_schema(self.path(key)).names)
        except (OSError, pa.ArrowException):
            return False
        return names >= set(self.study.metrics)

    def claim(self, trials: Sequence[Trial], *, force: bool = False) -> list[Path]:
        """Make the folder this study's: refuse (ForeignResultsError) one holding another study's
        rows unless `force`, which deletes them (returned); write study.json."""
        keys = {trial.key for trial in trials}
        foreign = [self.path(key) for key in sorted(self.present() - keys) if not self._ours(key)]
        if foreign and not force:
            raise ForeignResultsError(
                f"{self.out}: holds {len(foreign)} trial(s) not of study {self.study.name}"
                f" ({self.study.file}), e.g. {foreign[0].name}: written by another study file or another"
                " version of this one; choose another --out, or --force to delete them"
            )
        self._make_folder()
        for path in [*foreign, *self.trials.glob(f"*{_TEMP}")]:
            path.unlink(missing_ok=True)
        record = {"name": self.study.name, "file": self.study.file, "keys": sorted(keys)}
        atomic_write_text(self.out / "study.json", json.dumps(record, indent=1))
        return foreign

    def _make_folder(self) -> None:
        """DIR/trials/ created; an `out` that is a file, or cannot be created, ResultsFolderError."""
        for folder in (self.out, *self.out.parents):
            if folder.exists() and not folder.is_dir():
                what = "it is" if folder == self.out else f"{folder} is"
                raise ResultsFolderError(f"--out {self.out}: {what} a file, expected a folder")
        try:
            self.trials.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ResultsFolderError(
                f"--out {self.out}: cannot create the folder {self.trials} ({exc.strerror or exc})"
            ) from None

    def _ours(self, key: str) -> bool:
        """Whether the row `key` is one of this study's trials at a seed of another run (`--seeds`):
        its condition and subject give that key at its seed."""
        try:
            row = self.read_row(key)
            condition = self.study.condition(row["condition"])
        except (OSError, KeyError, IndexError, pa.ArrowException):
            return False
        if row["subject"] not in self.study.subjects or not isinstance(row["seed"], int):
            return False
        document = self.study.document(condition, row["subject"])
        return trial_key(document, row["seed"], condition.limiting) == key

    def write(self, row: dict[str, Any]) -> Path:
        """The row as its own Parquet file, whole or not at all."""
        table = pa.Table.from_pylist([row], schema=self.schema)
        buffer = pa.BufferOutputStream()
        pq.write_table(table, buffer)
        return atomic_write_bytes(self.path(row["trial_key"]), buffer.getvalue().to_pybytes())

    def status(self, key: str) -> str | None:
        """The status of the row `key` (`ok`, `error`); None when it cannot be read."""
        try:
            return pq.read_table(self.path(key), columns=["status"]).column("status")[0].as_py()
        except (OSError, KeyError, IndexError, pa.ArrowException):
            return None

    def read_row(self, key: str) -> dict[str, Any]:
        return pq.read_table(self.path(key)).to_pylist()[0]

    def read(self, trials: Sequence[Trial]) -> list[dict[str, Any]]:
        """The rows of `trials` that have one, in the order of `trials`. A row's `study`,
        `condition` and level columns are its Trial's (keys map 1:1 to trials): a condition or a
        level renamed since the row was written keeps its rows under the new name."""
        present = self.present()
        rows = []
        for trial in trials:
            if trial.key in present:
                row = self.read_row(trial.key)
                row.update(study=trial.study, condition=trial.condition, **trial.levels)
                rows.append(row)
        return rows


def _sync_replace(temp: Path, path: Path) -> None:
    """`temp` flushed to the disk, then renamed to `path` (atomic on POSIX)."""
    with open(temp, "rb") as handle:
        os.fsync(handle.fileno())
    os.replace(temp, path)


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """`data` as the file `path`, whole or not at all: written to `<name>.<pid>.tmp` beside it
    (its folder created), flushed to the disk and renamed onto it. A run killed midway leaves
    the old file (or none) and a temporary file, which the next run of the study removes."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.with_name(f"{path.name}.{os.getpid()}{_TEMP}")
    temp.write_bytes(data)
    _sync_replace(temp, path)
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """`text` (UTF-8) as the file `path`, whole or not at all (atomic_write_bytes)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


__all__ = [
    "SUFFIX",
    "ForeignResultsError",
    "Results",
    "ResultsFolderError",
    "atomic_write_bytes",
    "atomic_write_text",
    "row_schema",
]
