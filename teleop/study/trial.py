"""A trial: one condition's resolved session document for one subject, and a seed. Its key is the
SHA-256 of the canonical JSON of both (docs/studies.md, "Trial keys"): the same on every machine
and for every run, so a results folder knows which trials it holds. `run_trial` runs one and
returns its row; it is a module-level function of picklable arguments, so a process pool and Ray
run the same function."""

from __future__ import annotations

import hashlib
import json
import math
import shutil
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from teleop.study.metrics import compute_metrics
from teleop.study.record import TrialRecord

if TYPE_CHECKING:
    from teleop.study.config import StudyConfig

# The columns of every row, before the factors' and the metrics' (docs/studies.md, "Outputs").
ROW_COLUMNS = ("study", "condition", "subject", "seed", "trial_key", "status", "message", "wall_s", "trace")


def canonical_json(value: object) -> str:
    """`value` as JSON with sorted keys and no whitespace; floats as Python's repr writes them
    (the shortest text that reads back to the same double), so equal documents give equal text."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True, default=_unjsonable)


def _unjsonable(value: object) -> object:
    raise TypeError(f"a session document holds {type(value).__name__} {value!r}: not a YAML scalar of JSON")


def trial_key(document: dict, seed: int, limit: bool = True) -> str:
    """The trial key: sha256 of canonical_json({"document": document, "seed": seed}), hex; a
    trial run without limiting (`limit` False) adds `"limit": false` (so every limited trial's
    key is the one it had before `limiting` existed)."""
    value: dict[str, Any] = {"document": document, "seed": seed}
    if not limit:
        value["limit"] = False
    text = canonical_json(value)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class Trial:
    """One run: the study's and the condition's names, the condition's levels (factor -> level),
    the subject (None: none), the seed, the resolved session document, the base session file (its
    relative references are read from its folder), the trial key, and `limit`: False runs the
    session without tip-force limiting (run_session(limit=False)), still watched against the
    file's limit (its `scaling/force_limit`, time above it, safety events)."""

    study: str
    condition: str
    levels: dict[str, str]
    subject: int | None
    seed: int
    document: dict = field(repr=False)
    base: str
    key: str
    limit: bool = True


def expand_trials(study: StudyConfig, seeds: Sequence[int] | None = None) -> list[Trial]:
    """The study's trials, condition by condition, subject by subject, seed by seed; `seeds`
    replaces the study's own (`--seeds`)."""
    trials = []
    for condition in study.conditions:
        for subject in study.subjects:
            document = study.document(condition, subject)
            for seed in study.seeds if seeds is None else seeds:
                key = trial_key(document, seed, condition.limiting)
                trials.append(
                    Trial(
                        study.name, condition.name, dict(condition.levels), subject, seed, document,
                        str(condition.base), key, condition.limiting,
                    )
                )  # fmt: skip
    return trials


def _row(trial: Trial, trace_path: str | None) -> dict[str, Any]:
    """A row of `trial` before its run: status "ok", no message, wall_s NaN."""
    return {
        "study": trial.study, "condition": trial.condition, "subject": trial.subject,
        "seed": trial.seed, "trial_key": trial.key, "status": "ok", "message": None,
        "wall_s": math.nan, "trace": trace_path, **trial.levels,
    }  # fmt: skip


def worker_died(args: tuple, reason: str) -> dict[str, Any]:
    """The error row of the trial of `run_trial`'s `args` whose worker process died running it
    (twice: the executor reran it alone), `reason` saying how (`signal SIGKILL`); metrics NaN."""
    trial, _trace_path, metrics = args
    row = _row(trial, None)  # a trace the dead process left is partial: not a kept trace
    row.update(status="error", message=f"the trial's worker process died ({reason})")
    row.update({name: math.nan for name in metrics})
    return row


def run_trial(trial: Trial, trace_path: str | None, metrics: Sequence[str]) -> dict[str, Any]:
    """Run `trial`; its row (docs/studies.md, "Outputs"). The trace goes to `trace_path` (kept) or
    to a temporary file (deleted). Any exception becomes a row with status "error" and the
    message, its metrics NaN: one failed trial never loses the study."""
    from teleop.session.config import load_session_document  # the session stack: in the worker
    from teleop.session.runner import run_session
    from teleop.trace import read_events, read_trace
    from teleop.trace_process import writer_in_process

    start = time.perf_counter()
    row = _row(trial, trace_path)
    folder = None if trace_path is not None else tempfile.mkdtemp(prefix="vfteleop-trial-")
    path = Path(trace_path) if trace_path is not None else Path(folder) / f"{trial.key}.rrd"
    values = {name: math.nan for name in metrics}
    try:
        config = load_session_document(trial.document, trial.base)
        path.parent.mkdir(parents=True, exist_ok=True)
        with writer_in_process():  # the worker's core is the trial's budget: no writer process
            summary = run_session(config, path, seed=trial.seed, limit=trial.limit)
        record = TrialRecord(
            channels=read_trace(path), summary=summary, events=tuple(read_events(path)), config=config
        )
        values = {name: float(value) for name, value in compute_metrics(metrics, record).items()}
    except Exception as exc:  # a trial's failure is its row's, not the study's
        row.update(status="error", message=f"{type(exc).__name__}: {exc}")
        if trace_path is not None and not path.is_file():
            row["trace"] = None
    finally:
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
    row.update(values)
    row["wall_s"] = time.perf_counter() - start
    return row


__all__ = ["ROW_COLUMNS", "Trial", "canonical_json", "expand_trials", "run_trial", "trial_key", "worker_died"]
