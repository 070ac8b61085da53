"""`run_study`: a study's trials -> an executor -> one Parquet row each as they finish -> the
summaries, the comparisons and the report (docs/studies.md). Trials with a row already are not
run again (resume); traces are kept for a few trials only (`trace_every`)."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from teleop.study import report, stats
from teleop.study.config import StudyConfig
from teleop.study.executor import Executor, ExecutorError, LocalExecutor, RayExecutor
from teleop.study.folder_lock import exclusive
from teleop.study.progress import Progress
from teleop.study.results import Results
from teleop.study.trial import Trial, expand_trials, run_trial, worker_died

EXECUTORS = ("local", "ray")
_SEED_ITEM = re.compile(r"(\d+)(?:-(\d+))?")


def parse_seeds(text: str) -> tuple[int, ...]:
    """`--seeds` text: comma-separated integers >= 0 and inclusive ranges `a-b` (a <= b), e.g.
    `1-5,9` -> (1, 2, 3, 4, 5, 9); each seed once. Anything else: ValueError saying what."""
    seeds: list[int] = []
    seen: set[int] = set()  # a set: `in` on the list was quadratic (0-99999: 51 s)
    for item in text.split(","):
        match = _SEED_ITEM.fullmatch(item.strip())
        if not match:
            raise ValueError(f"--seeds {text!r}: {item!r} is not a seed or a range a-b (e.g. 1-5,9)")
        first = int(match.group(1))
        last = first if match.group(2) is None else int(match.group(2))
        if last < first:
            raise ValueError(f"--seeds {text!r}: the range {item!r} ends before it starts")
        if last - first >= 100_000:
            raise ValueError(f"--seeds {text!r}: the range {item!r} is more than 100000 seeds")
        for seed in range(first, last + 1):
            if seed in seen:
                raise ValueError(f"--seeds {text!r}: seed {seed} is given twice")
            seen.add(seed)
            seeds.append(seed)
    return tuple(seeds)


@dataclass(frozen=True)
class StudyResult:
    """A run of a study: every trial's row (this run's and the earlier runs'), the files written
    (name -> path, or paths), how many trials ran now, were already done, failed; the main table
    (teleop.study.report.main_table)."""

    rows: list[dict[str, Any]]
    paths: dict[str, Any]
    ran: int
    skipped: int
    failed: int
    table: str
    extra: dict[str, Any] = field(default_factory=dict)


def trace_paths(trials: Sequence[Trial], out: Path, every: int | None) -> dict[str, str]:
    """The trials whose trace is kept (key -> DIR/traces/<condition>/<subject>-<seed>.rrd):
    every `every`-th trial (the 1st, the (K+1)th...), or by default each condition's first."""
    if every is not None and (isinstance(every, bool) or not isinstance(every, int) or every < 1):
        raise ValueError(f"--trace-every: got {every!r}, expected an integer >= 1")
    kept: dict[str, str] = {}
    seen: set[str] = set()
    for index, trial in enumerate(trials):
        keep = index % every == 0 if every is not None else trial.condition not in seen
        seen.add(trial.condition)
        if keep:
            subject = "none" if trial.subject is None else trial.subject
            kept[trial.key] = str(
                (out / "traces" / trial.condition / f"{subject}-{trial.seed}.rrd").resolve()
            )
    return kept


def make_executor(kind: str, workers: int, ray_address: str | None = None) -> Executor:
    """`local`: a pool of `workers` processes; `ray`: Ray tasks on the cluster at `ray_address`,
    or on a local Ray of `workers` CPUs. An unreachable cluster raises ExecutorError here."""
    if kind == "local":
        if ray_address is not None:
            raise ValueError("--ray-address: only with --executor ray")
        return LocalExecutor(workers)
    if kind == "ray":
        return RayExecutor(ray_address, None if ray_address is not None else workers)
    raise ValueError(f"--executor: got {kind!r}, expected one of {', '.join(EXECUTORS)}")


def run_study(
    config: StudyConfig,
    out: str | Path,
    *,
    workers: int,
    executor: str | Executor = "local",
    ray_address: str | None = None,
    seeds: Sequence[int] | None = None,
    trace_every: int | None = None,
    force: bool = False,
    progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> StudyResult:
    """Run the study's missing trials into `out` and report them all (docs/studies.md).
    `executor`: "local", "ray" (`make_executor`) or an Executor of the caller's.
    Raises ExecutorError (Ray missing or unreachable) and ForeignResultsError (`out` holds
    another study's rows and not `force`) before any trial runs. `log` (e.g. print to stderr)
    is told what the run does beyond the missing trials: the failed trials it retries."""
    out = Path(out)
    trials = expand_trials(config, seeds)
    pool = (  # an unreachable cluster: refused before any file is written
        executor if isinstance(executor, Executor) else make_executor(executor, workers, ray_address)
    )
    results = Results(out, config)
    with exclusive(out):  # one run per folder (teleop/study/folder_lock.py)
        removed = results.claim(trials, force=force)
        done = results.done()
        pending = [trial for trial in trials if trial.key not in done]
        retried = _retried(results, pending, log)
        kept = trace_paths(trials, out, trace_every)
        bar = Progress(len(trials), len(trials) - len(pending), enabled=progress)
        bar.show()
        failed = _run(pool, pending, kept, config.metrics, results, bar)
        rows = results.read(trials)
        paths: dict[str, Any] = {"out": out, "study": out / "study.json", "trials": results.trials}
        paths["traces"] = sorted(row["trace"] for row in rows if row["trace"])
        table = _analyse(config, out, rows, paths)
    extra = {"removed": [str(p) for p in removed], "retried": retried}
    return StudyResult(rows, paths, len(pending), len(trials) - len(pending), failed, table, extra)


def _retried(results: Results, pending: list[Trial], log: Callable[[str], None] | None) -> int:
    """How many of `pending` have a row that is not done (an error row, one without a column for
    a metric the study has since gained, one that cannot be read): they run again, and `log`
    says so."""
    present = results.present()
    again = [trial for trial in pending if trial.key in present]
    failed = sum(results.status(trial.key) == "error" for trial in again)
    if log is not None and failed:
        log(f"retrying {failed} failed trials")
    if log is not None and len(again) > failed:
        log(f"rerunning {len(again) - failed} trials whose rows lack a metric of the study or cannot be read")
    return len(again)


class ExecutorFailedError(RuntimeError):
    """The executor itself failed (a cluster lost; a trial that kills its worker process is an
    error row, not this): the rows written are kept, the trials without one run when the study
    is run again."""


def _run(pool: Executor, pending: list[Trial], kept: dict, metrics: tuple, results: Results, bar) -> int:
    """Run `pending`, each row written as it arrives; the number of failed trials. A trial's
    own failure is its row (run_trial), and so is a trial that kills its worker process
    (worker_died); the executor's own failure raises ExecutorFailedError."""
    failed = written = 0
    work = [(trial, kept.get(trial.key), metrics) for trial in pending]
    arriving = iter(pool.map_unordered(run_trial, work, died=worker_died) if pending else ())
    try:
        while True:
            try:
                row = next(arriving)
            except StopIteration:
                break
            except ExecutorError:  # it could not start: the caller's (a usage error)
                raise
            except Exception as exc:  # the executor itself failed (a cluster lost)
                raise ExecutorFailedError(
                    f"the executor failed after {written} of {len(pending)} trials"
                    f" ({type(exc).__name__}: {exc}); the finished trials are kept in {results.out}:"
                    " run the study again to run the rest"
                ) from exc
            results.write(row)  # a row that cannot be written (disk full) raises as it is
            written += 1
            failed += row["status"] != "ok"
            bar.advance(failed=row["status"] != "ok")
    finally:
        bar.close()
    return failed


def _analyse(config: StudyConfig, out: Path, rows: list[dict], paths: dict[str, Any]) -> str:
    """The summaries, comparisons and report (teleop.study.stats, teleop.study.report) into
    `paths`; the main table."""
    names = [condition.name for condition in config.conditions]
    summaries = stats.summarize(rows, names, config.metrics)
    comparisons = stats.compare(rows, config.comparisons, config.metrics)
    paths["summary_csv"], paths["summary_json"] = stats.write_summary(out, summaries, comparisons)
    paths["report"] = report.write_report(out, config, rows, summaries, comparisons)
    return report.main_table(config, summaries, rows)


__all__ = [
    "EXECUTORS",
    "ExecutorFailedError",
    "StudyResult",
    "make_executor",
    "parse_seeds",
    "run_study",
    "trace_paths",
]
