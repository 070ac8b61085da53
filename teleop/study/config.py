"""A study file (`configs/studies/*.yaml`, docs/studies.md), read and validated: the base session,
the conditions (named overrides of its keys, or the product of factors' levels), the subjects
and seeds, the metrics, the comparisons, the plots and the seed's table. Every error names the
study file and the key path, as a session file's do; every condition's resolved session (for
every subject) is validated by the session reader, admission included, before any trial runs:
an override naming a key the session does not have is refused here, not in a worker an hour in.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from core.config import ConfigError, Reader, read_yaml
from sims.subjects import MAX_SUBJECT
from teleop.session.config import load_session_document
from teleop.study.metrics import METRICS
from teleop.study.overrides import OverrideError, apply_set, apply_unset, segments, session_key_path
from teleop.study.plots_peel import check_outline_plots  # issue 16 part 3
from teleop.study.trial import ROW_COLUMNS, canonical_json

PLOT_KINDS = (
    "rate",
    "line",
    "outline",
    "tissue_curve",
)  # issue 16: outline (plots_peel.py), tissue_curve (plots_tissue.py)
_TOP = ("study", "metrics", "conditions", "factors", "comparisons", "plots", "seed_table", "seed_figures")
# Names become folders (DIR/traces/<condition>/) and columns: no '/', no spaces.
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}")


@dataclass(frozen=True)
class Override:
    """One change of a session document: `op` "set" (path := value) or "unset"; `origin` names
    where the study file gives it, for errors (`conditions.guided`)."""

    origin: str
    op: str
    path: str
    value: Any = None


@dataclass(frozen=True)
class Condition:
    """A condition: its name, its factors' levels (factor -> level name; empty without factors),
    its base session file, the keys it sets and unsets, and its session document (the base with
    the overrides, before the subject and the study's duration: `StudyConfig.document`);
    `limiting` False (`limiting: false`): the session run without tip-force limiting."""

    name: str
    levels: dict[str, str]
    base: Path
    set: dict[str, Any]
    unset: tuple[str, ...]
    overrides: tuple[Override, ...] = field(repr=False, compare=False, default=())
    document: dict = field(repr=False, compare=False, default_factory=dict)
    # False: its trials run without tip-force limiting, still watched against the file's limit
    limiting: bool = True


@dataclass(frozen=True)
class PlotSpec:
    """A characteristic plot: `kind` (rate, line), the metric, and factor names for the x axis,
    the hue and the facets (None: not split)."""

    kind: str
    metric: str
    x: str
    hue: str | None = None
    facet: str | None = None


@dataclass(frozen=True)
class SeedTable:
    """The seed's table for the study: its slide, the citation, per metric (label, scale from
    SI to the seed's units, spread: None when the seed's ± is the SD across its trials, else
    the metric whose mean over our trials is the same kind of spread, e.g. path_error_sd_m for
    a ± that is the SD of the samples within trials), per condition (label, metric -> (mean,
    sd) in the seed's units)."""

    slide: int
    source: str
    columns: dict[str, tuple[str, float, str | None]]
    rows: dict[str, tuple[str, dict[str, tuple[float, float]]]]


@dataclass(frozen=True)
class SeedFigures:
    """The seed's figures that are not a table of mean ± SD per condition (a range, an "about"):
    its slide, the citation, and per figure (what it is, the seed's words, the study metrics ours
    are in), shown in the report beside our tables."""

    slide: int
    source: str
    figures: tuple[tuple[str, str, tuple[str, ...]], ...]


@dataclass(frozen=True)
class StudyConfig:
    name: str
    file: str
    conditions: tuple[Condition, ...]
    factors: tuple[str, ...]
    subjects: tuple[int | None, ...]
    seeds: tuple[int, ...]
    duration: float | None  # s: every trial's session.duration (None: each session's own)
    metrics: tuple[str, ...]
    comparisons: tuple[tuple[str, str], ...]
    plots: tuple[PlotSpec, ...] = ()
    seed_table: SeedTable | None = None
    seed_figures: SeedFigures | None = None

    def condition(self, name: str) -> Condition:
        for condition in self.conditions:
            if condition.name == name:
                return condition
        raise KeyError(name)

    def document(self, condition: Condition, subject: int | None) -> dict:
        """The session document of `condition`'s trials for `subject`: its document with
        `operator.subject` (when the study has subjects) and `session.duration` (when it sets one)."""
        document = copy.deepcopy(condition.document)
        for override in _study_overrides(self, condition, subject):
            apply_set(document, override.path, override.value)
        return document


def _study_overrides(study: StudyConfig, condition: Condition, subject: int | None) -> list[Override]:
    head = f"conditions.{condition.name}"
    overrides = []
    if subject is not None:
        overrides.append(Override(f"{head}: study.subjects ({subject})", "set", "operator.subject", subject))
    if study.duration is not None:
        overrides.append(Override(f"{head}: study.duration", "set", "session.duration", study.duration))
    return overrides


def load_study(path: str | Path) -> StudyConfig:
    """Read and validate a study file, every condition's session included (see the module)."""
    file = str(path)
    reader = Reader(file)
    top = reader.mapping(read_yaml(path), "", ("study", "metrics"), _TOP[2:])
    name, base, subjects, seeds, duration = _head(reader, top["study"])
    if ("conditions" in top) == ("factors" in top):
        raise reader.fail("<top level>", sorted(top), "either conditions or factors (exactly one of them)")
    if "conditions" in top:
        factors, conditions = (), _conditions(reader, top["conditions"], base)
    else:
        factors, conditions = _factors(reader, top["factors"], base)
    metrics = _metrics(reader, top["metrics"])
    for factor in factors:  # a factor is a column of the rows, beside these
        if factor in ROW_COLUMNS or factor in metrics:
            raise reader.fail(f"factors.{factor}", factor, "a name other than a row column or a metric's")
    names = tuple(c.name for c in conditions)
    study = StudyConfig(
        name=name,
        file=file,
        conditions=conditions,
        factors=factors,
        subjects=subjects,
        seeds=seeds,
        duration=duration,
        metrics=metrics,
        comparisons=_comparisons(reader, top.get("comparisons", []), names),
        plots=_plots(reader, top.get("plots", []), metrics, factors, conditions),
        seed_table=_seed_table(reader, top.get("seed_table"), metrics, names),
        seed_figures=_seed_figures(reader, top.get("seed_figures"), metrics),
    )
    _check_owned(reader, study)
    validate_sessions(study)
    check_outline_plots(study)  # issue 16 part 3: an outline plot's hue/facet and steering front
    _check_distinct(reader, study)
    return study


def _head(reader: Reader, value: object) -> tuple[str, Path | None, tuple, tuple[int, ...], float | None]:
    """`study:`: (name, base session or None, subjects, seeds, duration or None)."""
    keys = ("name", "base", "subjects", "trials", "seeds", "duration")
    head = reader.mapping(value, "study", (), keys)
    name = reader.string(head.get("name", Path(reader.file).stem), "study.name")
    if not _NAME.fullmatch(name):
        raise reader.fail("study.name", name, "letters, digits, '_', '.', '+' and '-' (at most 100)")
    base = reader.path(head["base"], "study.base") if "base" in head else None
    duration = head.get("duration")
    if duration is not None:
        duration = reader.seconds(duration, "study.duration", positive=True)
    return name, base, _subjects(reader, head.get("subjects")), _seeds(reader, head), duration


def _subjects(reader: Reader, value: object) -> tuple[int | None, ...]:
    """An int N (subjects 1..N), a list of distinct ids, or absent (one trial set, no subject)."""
    if value is None:
        return (None,)
    if isinstance(value, int) and not isinstance(value, bool):
        count = reader.integer(value, "study.subjects", minimum=1)
        if count > MAX_SUBJECT:
            raise reader.fail("study.subjects", value, f"at most {MAX_SUBJECT} subjects")
        return tuple(range(1, count + 1))
    ids = _distinct_integers(reader, value, "study.subjects", "subject ids")
    for index, subject in enumerate(ids):
        if subject > MAX_SUBJECT:
            raise reader.fail(f"study.subjects[{index}]", subject, f"an integer <= {MAX_SUBJECT}")
    return ids


def _seeds(reader: Reader, head: dict) -> tuple[int, ...]:
    """`trials: N` (seeds 1..N) or `seeds: [...]`, exactly one."""
    if ("trials" in head) == ("seeds" in head):
        raise reader.fail("study", sorted(head), "either trials (a count) or seeds (a list), exactly one")
    if "trials" in head:
        return tuple(range(1, reader.integer(head["trials"], "study.trials", minimum=1) + 1))
    return _distinct_integers(reader, head["seeds"], "study.seeds", "seeds")


def _distinct_integers(reader: Reader, value: object, key: str, what: str) -> tuple[int, ...]:
    items = reader.sequence(value, key, f"distinct {what} (integers >= 0)", empty=False)
    numbers = tuple(reader.integer(item, f"{key}[{i}]", minimum=0) for i, item in enumerate(items))
    for index, number in enumerate(numbers):
        if number in numbers[:index]:
            raise reader.fail(f"{key}[{index}]", number, f"distinct {what} (given twice)")
    return numbers


def _name_of(reader: Reader, name: object, key: str, pattern: re.Pattern = _NAME) -> str:
    """A condition, factor or level name: a string (an int or float as written: `0.2`) fit for
    a folder name; YAML's booleans (on, off, yes, no) are refused, to be quoted."""
    if isinstance(name, bool) or name is None:
        quote = "a name; quote it ('on', 'off', 'yes', 'no', 'null' are YAML values)"
        raise reader.fail(key, name, quote)
    text = str(name) if isinstance(name, int | float) else name
    if not isinstance(text, str) or not pattern.fullmatch(text):
        raise reader.fail(key, name, "a name of letters, digits, '_', '.', '+' and '-' (at most 100)")
    return text


def _overrides(
    reader: Reader, value: object, key: str, origin: str
) -> tuple[Path | None, list[Override], bool | None]:
    """A condition's or a level's mapping: (its own base or None, its unsets then its sets, its
    `limiting` or None when it gives none)."""
    table = reader.mapping(value, key, (), ("base", "set", "unset", "limiting"), none_is_empty=True)
    base = reader.path(table["base"], f"{key}.base") if "base" in table else None
    limiting = reader.boolean(table["limiting"], f"{key}.limiting") if "limiting" in table else None
    changes = table.get("set", {})
    if not isinstance(changes, dict):
        raise reader.fail(f"{key}.set", changes, "a mapping of dotted key paths to values")
    unset = reader.strings(table.get("unset", []), f"{key}.unset")
    overrides = [Override(origin, "unset", path) for path in unset]
    overrides += [Override(origin, "set", path, data) for path, data in changes.items()]
    for override in overrides:
        try:
            segments(override.path)
        except OverrideError as exc:
            raise reader.fail(f"{origin}: {override.op}: {exc.path}", exc.value, exc.expected) from None
        try:  # the value is hashed into the trial key: a YAML timestamp has no JSON text
            canonical_json(override.value)
        except TypeError:
            expected = "a YAML value of JSON (a string, number, boolean, null, list or mapping; quote a date)"
            raise reader.fail(f"{key}: set: {override.path}", override.value, expected) from None
    return base, overrides, limiting


def _conditions(reader: Reader, value: object, base: Path | None) -> tuple[Condition, ...]:
    if not isinstance(value, dict) or not value:
        raise reader.fail("conditions", value, "a mapping of condition names to overrides")
    conditions = []
    for raw, table in value.items():
        name = _name_of(reader, raw, f"conditions.{raw}")
        own, overrides, limiting = _overrides(reader, table, f"conditions.{name}", f"conditions.{name}")
        condition = _condition(reader, name, {}, own or base, overrides, f"conditions.{name}")
        conditions.append(dataclasses.replace(condition, limiting=limiting is not False))
    return tuple(conditions)


def _factors(
    reader: Reader, value: object, base: Path | None
) -> tuple[tuple[str, ...], tuple[Condition, ...]]:
    """The conditions of a factorial study: one per combination of the factors' levels, named
    `factor=level,...` in file order."""
    if not isinstance(value, dict) or not value:
        raise reader.fail("factors", value, "a mapping of factor names to their levels")
    factors: dict[str, dict[str, tuple[Path | None, list[Override], bool | None]]] = {}
    for raw, levels in value.items():
        factor = _name_of(reader, raw, f"factors.{raw}")
        if not isinstance(levels, dict) or not levels:
            raise reader.fail(f"factors.{factor}", levels, "a mapping of level names to overrides")
        factors[factor] = {}
        for raw_level, table in levels.items():
            level = _name_of(reader, raw_level, f"factors.{factor}.{raw_level}")
            factors[factor][level] = _overrides(reader, table, f"factors.{factor}.{level}", "")
    conditions = [
        _combined(reader, dict(zip(factors, combination, strict=True)), factors, base)
        for combination in itertools.product(*factors.values())
    ]
    return tuple(factors), tuple(conditions)


def _combined(reader: Reader, levels: dict, factors: dict, base: Path | None) -> Condition:
    """The condition of one combination of levels: their overrides in factor order; two levels
    giving a base, or setting the same key, contradict each other."""
    name = ",".join(f"{factor}={level}" for factor, level in levels.items())
    own: Path | None = None
    limiting: tuple[str, bool] | None = None  # (the level that gives it, its value)
    overrides: list[Override] = []
    for factor, level in levels.items():
        where = f"factors.{factor}.{level}"
        level_base, changes, level_limiting = factors[factor][level]
        if level_base is not None and own is not None:
            raise reader.fail(f"{where}.base", str(level_base), f"no second base in condition {name}")
        if level_limiting is not None and limiting is not None:
            raise reader.fail(
                f"{where}.limiting",
                level_limiting,
                f"no second limiting in condition {name} ({limiting[0]} gives one)",
            )
        own = own or level_base
        limiting = limiting if level_limiting is None else (where, level_limiting)
        for change in changes:
            clash = [o for o in overrides if o.path == change.path]
            if clash:
                raise reader.fail(
                    f"{where}: {change.op}: {change.path}",
                    change.value,
                    f"a key no other level of condition {name} changes ({clash[0].origin} does)",
                )
            overrides.append(Override(f"conditions.{name}: {where}", change.op, change.path, change.value))
    condition = _condition(reader, name, levels, own or base, overrides, f"conditions.{name}")
    return dataclasses.replace(condition, limiting=limiting is None or limiting[1])


def _condition(
    reader: Reader, name: str, levels: dict, base: Path | None, overrides: list[Override], key: str
) -> Condition:
    """The condition with its document: its base session's, with the overrides applied."""
    if base is None:
        raise reader.fail(f"{key}.base", None, "a base session (here or in study.base)")
    document = read_yaml(base)  # a fresh copy for this condition
    if not isinstance(document, dict):
        raise reader.fail(f"{key}.base", str(base), "a session file (a mapping with a session section)")
    for override in overrides:
        try:
            if override.op == "unset":
                apply_unset(document, override.path)
            else:
                apply_set(document, override.path, override.value)
        except OverrideError as exc:
            at = "" if exc.path == override.path else f" (at {exc.path})"
            where = f"{override.origin}: {override.op}: {override.path}"
            raise reader.fail(where, exc.value, f"{exc.expected}{at}") from None
    sets = {o.path: o.value for o in overrides if o.op == "set"}
    unsets = tuple(o.path for o in overrides if o.op == "unset")
    return Condition(name, dict(levels), base, sets, unsets, tuple(overrides), document)


def _check_owned(reader: Reader, study: StudyConfig) -> None:
    """A key the study itself sets in every trial (`session.duration` by study.duration,
    `operator.subject` by study.subjects) is not a condition's to change: the study's value
    would replace it, silently."""
    owned = []
    if study.duration is not None:
        owned.append(("session.duration", "study.duration"))
    if study.subjects != (None,):
        owned.append(("operator.subject", "study.subjects"))
    for condition in study.conditions:
        for override in condition.overrides:
            for key, owner in owned:
                if _reaches(override, key):
                    raise reader.fail(
                        f"{override.origin}: {override.op}: {override.path}",
                        override.value,
                        f"a key other than {key}, which {owner} sets in every trial",
                    )


def _reaches(override: Override, key: str) -> bool:
    """Whether `override` sets or unsets `key`: its path is the key, or a mapping holding it."""
    if override.path == key:
        return True
    if not key.startswith(override.path + "."):
        return False
    if override.op == "unset":
        return True
    node = override.value
    for part in key[len(override.path) + 1 :].split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


def _check_distinct(reader: Reader, study: StudyConfig) -> None:
    """Two conditions whose trials are one session (after the study's duration and subjects)
    would give them one key (the key is the document's and the seed's, not the condition's
    name): one trial under two names."""
    seen: dict[str, str] = {}
    for condition in study.conditions:
        for subject in study.subjects:
            text = canonical_json([study.document(condition, subject), condition.limiting])
            if seen.setdefault(text, condition.name) != condition.name:
                expected = (
                    f"a session other than condition {seen[text]}'s (with the study's duration and subjects)"
                )
                raise reader.fail(f"conditions.{condition.name}", "{...}", expected)


def _metrics(reader: Reader, value: object) -> tuple[str, ...]:
    names = reader.strings(value, "metrics")
    known = tuple(METRICS)
    if not names:
        raise reader.fail("metrics", value, "a non-empty list of metric names")
    for index, name in enumerate(names):
        if name not in known:
            raise reader.fail(f"metrics[{index}]", name, f"one of the metrics {', '.join(known)}")
        if name in names[:index]:
            raise reader.fail(f"metrics[{index}]", name, "each metric once")
    return names


def _comparisons(reader: Reader, value: object, names: tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    pairs = []
    for index, pair in enumerate(reader.sequence(value, "comparisons", "[condition, condition] pairs")):
        key = f"comparisons[{index}]"
        if not isinstance(pair, list) or len(pair) != 2:
            raise reader.fail(key, pair, "a pair [condition a, condition b]")
        a, b = (reader.enum(item, f"{key}[{i}]", names) for i, item in enumerate(pair))
        if a == b:
            raise reader.fail(f"{key}[1]", b, f"a condition other than {a}")
        pairs.append((a, b))
    return tuple(pairs)


def _plots(reader: Reader, value: object, metrics: tuple, factors: tuple, conditions: tuple) -> tuple:
    plots = []
    for index, entry in enumerate(reader.sequence(value, "plots", "plot mappings")):
        key = f"plots[{index}]"
        table = reader.mapping(entry, key, ("kind", "metric", "x"), ("hue", "facet"))
        kind = reader.enum(table["kind"], f"{key}.kind", PLOT_KINDS)
        metric = reader.enum(table["metric"], f"{key}.metric", metrics)
        choices = factors or ("(none: the study has no factors)",)
        x, hue, facet = (
            None if table.get(axis) is None else reader.enum(table[axis], f"{key}.{axis}", choices)
            for axis in ("x", "hue", "facet")
        )
        if x is None:
            raise reader.fail(f"{key}.x", None, f"one of {', '.join(choices)}")
        if kind == "line":
            for level in {c.levels[x] for c in conditions}:
                try:
                    float(level)
                except ValueError:
                    raise reader.fail(f"{key}.x", x, "a factor whose level names are numbers") from None
        plots.append(PlotSpec(kind, metric, x, hue, facet))
    return tuple(plots)


def _seed_figures(reader: Reader, value: object, metrics: tuple) -> SeedFigures | None:
    """`seed_figures: {slide, source, figures: [{what, seed, ours: [metric, ...]}, ...]}`."""
    if value is None:
        return None
    table = reader.mapping(value, "seed_figures", ("slide", "source", "figures"))
    items = table["figures"]
    if not isinstance(items, list) or not items:
        raise reader.fail("seed_figures.figures", items, "a non-empty list of {what, seed, ours}")
    figures = []
    for i, item in enumerate(items):
        key = f"seed_figures.figures.{i}"
        figure = reader.mapping(item, key, ("what", "seed", "ours"))
        ours = figure["ours"]
        if not isinstance(ours, list) or not ours or any(m not in metrics for m in ours):
            raise reader.fail(
                f"{key}.ours", ours, f"a non-empty list of the study's metrics: {', '.join(metrics)}"
            )
        what, seed = (
            reader.string(figure["what"], f"{key}.what"),
            reader.string(figure["seed"], f"{key}.seed"),
        )
        figures.append((what, seed, tuple(ours)))
    slide = reader.integer(table["slide"], "seed_figures.slide", minimum=1)
    return SeedFigures(slide, reader.string(table["source"], "seed_figures.source"), tuple(figures))


def _seed_table(reader: Reader, value: object, metrics: tuple, names: tuple) -> SeedTable | None:
    if value is None:
        return None
    table = reader.mapping(value, "seed_table", ("slide", "source", "columns", "rows"))
    columns = {}
    for metric, spec in reader.mapping(table["columns"], "seed_table.columns", (), metrics).items():
        key = f"seed_table.columns.{metric}"
        column = reader.mapping(spec, key, ("label", "scale"), ("spread",))
        label = reader.string(column["label"], f"{key}.label")
        spread = column.get("spread")
        if spread is not None and spread not in metrics:
            raise reader.fail(f"{key}.spread", spread, f"one of the study's metrics: {', '.join(metrics)}")
        columns[metric] = (label, reader.number(column["scale"], f"{key}.scale"), spread)
    rows = {}
    for condition, spec in reader.mapping(table["rows"], "seed_table.rows", (), names).items():
        key = f"seed_table.rows.{condition}"
        row = reader.mapping(spec, key, ("label",), tuple(columns))
        cells = {}
        for metric in columns:
            if metric in row:
                mean, sd = reader.vector(row[metric], f"{key}.{metric}", 2)
                cells[metric] = (float(mean), float(sd))
        rows[condition] = (reader.string(row["label"], f"{key}.label"), cells)
    slide = reader.integer(table["slide"], "seed_table.slide", minimum=1)
    return SeedTable(slide, reader.string(table["source"], "seed_table.source"), columns, rows)


def validate_sessions(study: StudyConfig) -> None:
    """Every condition's session for every subject, read and admitted as the trials will be; a
    refusal names the study file, the condition and the key (and the override that set it)."""
    for condition in study.conditions:
        for subject in study.subjects:
            try:
                session = load_session_document(study.document(condition, subject), condition.base)
            except ConfigError as exc:
                overrides = (*condition.overrides, *_study_overrides(study, condition, subject))
                raise _session_error(study, condition, overrides, exc) from None
            if not condition.limiting and session.limit is None:
                raise ConfigError(
                    study.file, f"conditions.{condition.name}: limiting", False,
                    "a session with a tip-force limit (scaling.limit) to run without it",
                )  # fmt: skip


def _session_error(
    study: StudyConfig, condition: Condition, overrides: tuple, exc: ConfigError
) -> ConfigError:
    """The session's error at the study's key: the override that reaches the key (the last one),
    else the condition and the session's key."""
    key = session_key_path(exc.key)
    where = f"conditions.{condition.name}: {exc.key}"
    for override in overrides:
        path = override.path
        if key == path or key.startswith(path + ".") or path.startswith(key + "."):
            where = f"{override.origin}: {override.op}: {exc.key}"
    reveal = "a value not shown" not in str(exc)
    return ConfigError(study.file, where, exc.value, f"{exc.expected} (in {exc.file})", reveal=reveal)


__all__ = [
    "PLOT_KINDS",
    "Condition",
    "Override",
    "PlotSpec",
    "SeedFigures",
    "SeedTable",
    "StudyConfig",
    "load_study",
    "validate_sessions",
]
