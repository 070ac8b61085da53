"""The study file's reader (teleop/study/config.py, docs/studies.md): overrides by dotted key,
factors, and the errors, each naming the study file, the condition and the key, before any
trial runs; the trial key (teleop/study/trial.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from core.config import ConfigError
from teleop.study.config import load_study
from teleop.study.overrides import OverrideError, apply_set, apply_unset
from teleop.study.trial import canonical_json, expand_trials, trial_key

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "sessions" / "skull_path_tracing.yaml"


def study_file(tmp_path: Path, body: str, head: str = "trials: 2") -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(f"study: {{name: tiny, base: {BASE}, duration: 0.2, {head}}}\n{body}")
    return path


def error_of(path: Path) -> str:
    with pytest.raises(ConfigError) as caught:
        load_study(path)
    return str(caught.value)


METRICS = "metrics: [path_error_mean_m, completion_s]\n"


def test_an_unknown_override_key_names_the_file_the_condition_and_the_key(tmp_path: Path) -> None:
    path = study_file(
        tmp_path, "conditions:\n  guided: {set: {sim.registration: {fiducial_eror: 0.0003}}}\n" + METRICS
    )
    message = error_of(path)
    assert message.startswith(f"{path}: conditions.guided: set: sim.registration.fiducial_eror: ")
    assert "fiducial_error" in message  # what was expected: the keys the section has


def test_a_bad_override_value_is_refused_at_its_key(tmp_path: Path) -> None:
    path = study_file(tmp_path, "conditions:\n  fast: {set: {operator.script.1.speed: 0.5}}\n" + METRICS)
    message = error_of(path)
    # the session reader's key (operator.script[1].speed) under the override that set it
    assert message.startswith(
        f"{path}: conditions.fast: set: operator.script[1].speed: got 0.5, expected at most"
    )


def test_unset_of_a_missing_key_is_an_error(tmp_path: Path) -> None:
    path = study_file(tmp_path, "conditions:\n  plain: {unset: [controller.nothing]}\n" + METRICS)
    assert error_of(path).startswith(f"{path}: conditions.plain: unset: controller.nothing: got None")


def test_an_unknown_metric_is_refused(tmp_path: Path) -> None:
    path = study_file(tmp_path, "conditions: {a: {}}\nmetrics: [completion_s, path_eror_mean_m]\n")
    assert error_of(path).startswith(
        f"{path}: metrics[1]: got 'path_eror_mean_m', expected one of the metrics"
    )


def test_a_comparison_of_an_unknown_condition_is_refused(tmp_path: Path) -> None:
    body = "conditions: {a: {}, b: {unset: [controller.constraints]}}\n" + METRICS
    path = study_file(tmp_path, body + "comparisons: [[a, c]]\n")
    assert error_of(path).startswith(f"{path}: comparisons[0][1]: got 'c', expected one of a, b")


def test_conditions_and_factors_together_are_refused(tmp_path: Path) -> None:
    body = "conditions: {a: {}}\nfactors: {limit: {'on': {}}}\n" + METRICS
    path = study_file(tmp_path, body)
    assert error_of(path).startswith(f"{path}: <top level>: got ")
    assert "either conditions or factors" in error_of(path)


def test_a_plot_of_an_unknown_factor_is_refused(tmp_path: Path) -> None:
    factors = "factors:\n  wire: {'on': {}, 'off': {unset: [controller.constraints]}}\n"
    path = study_file(tmp_path, factors + METRICS + "plots: [{kind: rate, metric: completion_s, x: speed}]\n")
    assert error_of(path).startswith(f"{path}: plots[0].x: got 'speed', expected one of wire")


def test_two_conditions_with_one_session_are_refused(tmp_path: Path) -> None:
    path = study_file(tmp_path, "conditions: {a: {}, b: {set: {session.seed: 3}}}\n" + METRICS)
    assert error_of(path) == (
        f"{path}: conditions.b: got '{{...}}', expected a session other than condition a's"
        " (with the study's duration and subjects)"
    )


@pytest.mark.parametrize(
    ("head", "override", "key", "owner"),
    [
        ("trials: 2", "{set: {session.duration: 0.5}}", "session.duration", "study.duration"),
        ("trials: 2", "{set: {session: {duration: 0.5}}}", "session.duration", "study.duration"),
        ("trials: 2, subjects: 2", "{set: {operator.subject: 3}}", "operator.subject", "study.subjects"),
    ],
)
def test_a_condition_may_not_set_a_key_the_study_sets(
    tmp_path: Path, head: str, override: str, key: str, owner: str
) -> None:
    path = study_file(tmp_path, f"conditions: {{a: {{}}, b: {override}}}\n" + METRICS, head=head)
    message = error_of(path)
    assert message.startswith(f"{path}: conditions.b: set: ")
    assert message.endswith(f"expected a key other than {key}, which {owner} sets in every trial")


def test_a_level_may_not_set_the_subject_the_study_sets(tmp_path: Path) -> None:
    factors = "factors:\n  who: {'a': {}, 'b': {set: {operator.subject: 3}}}\n"
    path = study_file(tmp_path, factors + METRICS, head="trials: 2, subjects: 2")
    assert error_of(path).startswith(
        f"{path}: conditions.who=b: factors.who.b: set: operator.subject: got 3, expected a key other"
    )


def test_a_yaml_timestamp_in_an_override_is_refused_at_its_key(tmp_path: Path) -> None:
    path = study_file(tmp_path, "conditions: {a: {set: {session.name: 2026-01-01}}}\n" + METRICS)
    assert error_of(path).startswith(
        f"{path}: conditions.a: set: session.name: got datetime.date(2026, 1, 1), expected a YAML value of JSON"
    )


def test_factors_expand_into_their_product(tmp_path: Path) -> None:
    factors = (
        "factors:\n"
        "  wire: {'on': {}, 'off': {unset: [controller.constraints]}}\n"
        "  tremor: {'0': {set: {operator.hand.stiffness: 100.0}}, '1': {set: {operator.hand.stiffness: 200.0}}}\n"
    )
    study = load_study(study_file(tmp_path, factors + METRICS, head="subjects: 2, seeds: [4, 7]"))
    names = [c.name for c in study.conditions]
    assert names == ["wire=on,tremor=0", "wire=on,tremor=1", "wire=off,tremor=0", "wire=off,tremor=1"]
    assert study.factors == ("wire", "tremor")
    assert study.conditions[2].levels == {"wire": "off", "tremor": "0"}
    off_1 = study.condition("wire=off,tremor=1")
    assert "constraints" not in off_1.document["controller"]
    assert off_1.document["operator"]["hand"]["stiffness"] == 200.0
    trials = expand_trials(study)
    assert len(trials) == 4 * 2 * 2  # conditions x subjects x seeds
    first = trials[0]
    assert (first.condition, first.subject, first.seed) == ("wire=on,tremor=0", 1, 4)
    assert first.document["operator"]["subject"] == 1 and first.document["session"]["duration"] == 0.2


def test_the_trial_key_is_the_sha256_of_the_canonical_json() -> None:
    document = {"c": {"d": "x"}, "b": [0.1, None], "a": 1}
    assert (
        canonical_json({"document": document, "seed": 3})
        == '{"document":{"a":1,"b":[0.1,null],"c":{"d":"x"}},"seed":3}'
    )
    # sha256sum of that text, computed outside Python
    assert trial_key(document, 3) == "64fa220fc76e49e061d02227705feac333faa35996f335601682e429614eeebe"
    # without limiting: "limit":false beside them, sha256sum of
    # {"document":{"a":1,"b":[0.1,null],"c":{"d":"x"}},"limit":false,"seed":3}
    assert trial_key(document, 3, limit=False) == (
        "1b127251e13e212577e49e036d2da62265f2563bd68f36deadd96a253957ad65"
    )
    assert trial_key(document, 3, limit=True) == trial_key(document, 3)


PEEL = ROOT / "configs" / "sessions" / "membrane_peel.yaml"


def test_a_limiting_false_level_gives_its_conditions_trials_without_limiting(tmp_path: Path) -> None:
    path = tmp_path / "peel.yaml"
    path.write_text(
        f"study: {{name: peel, base: {PEEL}, trials: 1}}\n"
        "factors:\n  limit: {'on': {}, 'off': {limiting: false}}\n  cv: {'0': {}, '1': {set: {session.seed: 9}}}\n"
        "metrics: [tears]\n"
    )
    study = load_study(path)
    assert [(c.name, c.limiting) for c in study.conditions] == [
        ("limit=on,cv=0", True), ("limit=on,cv=1", True), ("limit=off,cv=0", False), ("limit=off,cv=1", False),
    ]  # fmt: skip
    trials = expand_trials(study)
    assert [t.limit for t in trials] == [True, True, False, False]
    assert trials[2].document == trials[0].document  # the same session, run without limiting
    assert trials[2].key == trial_key(trials[2].document, 1, limit=False) != trials[0].key


def test_two_levels_giving_limiting_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "peel.yaml"
    path.write_text(
        f"study: {{name: peel, base: {PEEL}, trials: 1}}\n"
        "factors:\n  a: {'x': {limiting: false}}\n  b: {'y': {limiting: false}}\nmetrics: [tears]\n"
    )
    assert error_of(path) == (
        f"{path}: factors.b.y.limiting: got False, expected no second limiting in condition a=x,b=y"
        " (factors.a.x gives one)"
    )


def test_the_trial_key_differs_when_one_override_differs(tmp_path: Path) -> None:
    body = "conditions:\n  a: {set: {operator.hand.stiffness: 150.0}}\n  b: {set: {operator.hand.stiffness: 150.5}}\n"
    trials = expand_trials(load_study(study_file(tmp_path, body + METRICS)))
    keys = {(t.condition, t.seed): t.key for t in trials}
    assert keys[("a", 1)] != keys[("b", 1)] and keys[("a", 1)] != keys[("a", 2)]
    again = expand_trials(load_study(study_file(tmp_path, body + METRICS)))
    assert [t.key for t in again] == [t.key for t in trials]  # the same study, the same keys
    assert trials[0].key == trial_key(trials[0].document, 1)


def test_overrides_create_mappings_and_index_lists() -> None:
    document = {"sim": {"registration": None}, "operator": {"script": [{"hold": 0.3}, {"speed": 1.0}]}}
    apply_set(document, "sim.registration.fiducial_error", 0.0003)
    apply_set(document, "operator.script.1.speed", 0.5)
    apply_set(document, "scaling.limit", None)
    apply_unset(document, "operator.script.0")
    assert document == {
        "sim": {"registration": {"fiducial_error": 0.0003}},
        "operator": {"script": [{"speed": 0.5}]},
        "scaling": {"limit": None},
    }
    with pytest.raises(OverrideError, match="an index of the list of 1 items"):
        apply_set(document, "operator.script.3.speed", 0.5)
    with pytest.raises(OverrideError, match="a mapping or a list"):
        apply_set(document, "operator.script.0.speed.x", 1.0)


def test_a_seed_column_spread_must_be_one_of_the_studys_metrics(tmp_path: Path) -> None:
    table = (
        "seed_table: {slide: 60, source: seed, rows: {a: {label: A}},"
        " columns: {path_error_mean_m: {label: e, scale: 1000.0, spread: path_error_sd_m}}}\n"
    )
    path = study_file(tmp_path, "conditions: {a: {}}\n" + METRICS + table)
    assert error_of(path).startswith(
        f"{path}: seed_table.columns.path_error_mean_m.spread: got 'path_error_sd_m', expected one of"
    )
    accepted = study_file(
        tmp_path, "conditions: {a: {}}\n" + METRICS.replace("]", ", path_error_sd_m]") + table
    )
    assert load_study(accepted).seed_table.columns["path_error_mean_m"] == ("e", 1000.0, "path_error_sd_m")


def test_the_seeds_figures_name_the_studys_metrics(tmp_path: Path) -> None:
    figures = (
        "seed_figures: {slide: 57, source: seed, figures: [{what: rows, seed: 20-39, ours: [rows_mean]}]}\n"
    )
    path = study_file(tmp_path, "conditions: {a: {}}\n" + METRICS + figures)
    assert error_of(path).startswith(f"{path}: seed_figures.figures.0.ours: got ['rows_mean'], expected")
    accepted = study_file(
        tmp_path, "conditions: {a: {}}\n" + METRICS + figures.replace("rows_mean", "path_error_mean_m")
    )
    assert load_study(accepted).seed_figures.figures == (("rows", "20-39", ("path_error_mean_m",)),)
    empty = study_file(
        tmp_path, "conditions: {a: {}}\n" + METRICS + "seed_figures: {slide: 57, source: s, figures: []}\n"
    )
    assert error_of(empty).startswith(f"{empty}: seed_figures.figures: got [], expected a non-empty list")


@pytest.mark.parametrize("name", ["path_tracing", "peel_limiting", "loop_rate"])
def test_the_shipped_studies_load(name: str) -> None:
    study = load_study(ROOT / "configs" / "studies" / f"{name}.yaml")
    assert study.name == name
    trials = expand_trials(study)
    assert (
        len({t.key for t in trials})
        == len(trials)
        == len(study.conditions) * len(study.subjects) * len(study.seeds)
    )
