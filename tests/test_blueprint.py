"""The layout a trace opens with (teleop/blueprint.py), read back from the trace's own blueprint
store with rerun's reader: which views each kind of session gets (the same choice as `teleop
report`), which entities each view shows, the `sim_time` timeline over the whole session; and
the plot channels it draws (teleop/plot_channels.py) against values computed by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from teleop import report
from teleop.blueprint import FORCE_STYLE, kinds_of
from teleop.plot_channels import FORCE, PATH_OUTPUTS, PlotDerivation, plot_channels
from teleop.session import load_session, run_session
from teleop.trace import TraceRecorder, read_trace

ROOT = Path(__file__).resolve().parents[1]
TICKS = 8

# --- reading a blueprint back ---------------------------------------------------------------


def _value(column: pa.Array):
    """A component's last logged value: a boundary union as its kind's name (an infinite one
    reads as None in to_pylist, like an unset one), anything else as a Python value."""
    values = column.flatten() if pa.types.is_list(column.type) else column
    if pa.types.is_struct(values.type) and values.type.get_field_index("start") >= 0:
        return [_range(values, row) for row in range(len(values))]
    if pa.types.is_struct(values.type) and values.type.get_field_index("range") >= 0:
        ranges = values.field("range")
        timelines = values.field("timeline").to_pylist()
        return [(timelines[row], *_range(ranges, row)) for row in range(len(values))]
    return values.to_pylist()


def _range(ranges: pa.StructArray, row: int) -> tuple[str, str]:
    kinds = []
    for side in ("start", "end"):
        union = ranges.field(side)
        code = union.type_codes[row].as_py()
        kinds.append(union.type.field(union.type.type_codes.index(code)).name)
    return kinds[0], kinds[1]


def read_blueprint(path: Path) -> dict[str, dict]:
    """The trace's (one) blueprint: blueprint entity path -> component -> value."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    found: dict[str, dict] = {}
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        components = found.setdefault(chunk.entity_path, {})
        for field in batch.schema:
            if ":" in field.name and len(batch):
                components[field.name] = _value(batch.column(field.name).slice(len(batch) - 1))
    return found


def views(blueprint: dict[str, dict]) -> dict[str, dict]:
    """Each view by its name: class, origin, contents query and the view's own parts
    (its time axis, visible ranges, legend, overrides) under their blueprint paths."""
    named = {}
    for path, components in blueprint.items():
        if path.startswith("/view/") and path.count("/") == 2:
            parts = {sub[len(path) :]: c for sub, c in blueprint.items() if sub.startswith(path + "/")}
            named[components["ViewBlueprint:display_name"][0]] = {
                "class": components["ViewBlueprint:class_identifier"][0],
                "origin": components["ViewBlueprint:space_origin"][0],
                "query": parts["/ViewContents"]["ViewContents:query"],
                "parts": parts,
            }
    return named


def shown(view: dict, entities: set[str]) -> set[str]:
    """The entities a view's query selects: `+ path`, `- path`, `$origin`, `/**` for a subtree."""
    selected: set[str] = set()
    for rule in view["query"]:
        sign, _, expression = rule.strip().rpartition(" ")
        expression = expression.replace("$origin", view["origin"])
        subtree = expression.endswith("/**")
        root = expression.removesuffix("/**")
        matched = {e for e in entities if e == root or (subtree and e.startswith(root + "/"))}
        selected = selected - matched if sign == "-" else selected | matched
    return selected


def write_trace(path: Path, channels: dict[str, int], events: tuple = ()) -> Path:
    """A trace of `TICKS` ticks of the given channels (entity -> width), ones everywhere."""
    recorder = TraceRecorder(path, TICKS, 0.001)
    for entity, width in channels.items():
        recorder.channel(entity, width)[:] = 1.0
    for tick, text in events:
        recorder.event(tick, text)
    return recorder.close(TICKS)


# --- the views of each kind -------------------------------------------------------------------

COMMON = {"tissue/force": 3, "tip/force_sensed": 3, "tip/force_filtered": 3, "scaling/force_limit": 1}
CONTROLLER = {"controller/solve_us": 1, "controller/active_rows": 1, "controller/status": 1}
TELEOP = {"master/position": 3, "master/feedback_force": 3, "mapping/slave_in_master": 3}


def _with_plots(recorded: dict[str, int], tissue=None, paths=False, clearance=False, teleop=False) -> dict:
    plots = {plot.entity: plot.width for plot in plot_channels(tissue, clearance, teleop)}
    if paths:  # the writer's (teleop/trace_derived.py)
        plots.update({output.entity: 1 for output in PATH_OUTPUTS})
    return {**COMMON, **CONTROLLER, **recorded, **plots}


BASE_VIEWS = {
    "Scene": ("3D", "/world", set()),
    "Events": ("TextLog", "/events", {"/events"}),
    "Tissue force |F| and the limit [mN]": ("TimeSeries", "/plots/force_mN", {"/plots/force_mN"}),
    "Solve time [us]": ("TimeSeries", "/controller/solve_us", {"/controller/solve_us"}),
    "Active rows [count]": ("TimeSeries", "/controller/active_rows", {"/controller/active_rows"}),
    "Status [0 ok, 1 relaxed, 2 held]": ("TimeSeries", "/controller/status", {"/controller/status"}),
}
PEEL_VIEWS = {
    "Peeled length [mm]": ("TimeSeries", "/plots/peel/length_mm", {"/plots/peel/length_mm"}),
    "Flap tension [mN]": ("TimeSeries", "/plots/peel/tension_mN", {"/plots/peel/tension_mN"}),
}
CONTACT_VIEWS = {
    "Penetration depth [mm]": ("TimeSeries", "/plots/contact/depth_mm", {"/plots/contact/depth_mm"}),
    "Contact normal force [mN]": ("TimeSeries", "/plots/contact/force_mN", {"/plots/contact/force_mN"}),
}
MASTER_VIEWS = {
    "Master, mapped slave x y z [mm]": (
        "TimeSeries",
        "/plots/teleop",
        {"/plots/teleop/master_mm", "/plots/teleop/slave_in_master_mm"},  # not the gap beside them
    ),
    "Master-slave gap [um]": ("TimeSeries", "/plots/teleop/gap_um", {"/plots/teleop/gap_um"}),
    "Master feedback x y z [N]": ("TimeSeries", "/master/feedback_force", {"/master/feedback_force"}),
}
# Each kind of session: its channels, its views beyond BASE_VIEWS, its `teleop report` panels.
KINDS = {
    "membrane peel": (
        _with_plots({"tissue/peel": 4}, tissue="tissue/peel"),
        PEEL_VIEWS,
        {"tissue_force", "peel"},
    ),
    "slab or sphere contact": (
        _with_plots({"tissue/contact": 2}, tissue="tissue/contact"),
        CONTACT_VIEWS,
        {"tissue_force", "contact"},
    ),
    "path tracing": (
        _with_plots({"task/path_distance": 1}, paths=True),
        {"Tip to path [mm]": ("TimeSeries", "/plots/path/distance_mm", {"/plots/path/distance_mm"})},
        {"tissue_force", "path_distance"},
    ),
    "sinus boundary": (
        _with_plots({"controller/clearance": 1}, clearance=True),
        {
            "Shaft clearance to the anatomy [mm]": (
                "TimeSeries",
                "/plots/clearance/shaft_mm",
                {"/plots/clearance/shaft_mm"},
            )
        },
        {"tissue_force", "clearance"},
    ),
    "teleoperated surface following": (
        _with_plots({"tissue/contact": 2, **TELEOP}, tissue="tissue/contact", teleop=True),
        {**CONTACT_VIEWS, **MASTER_VIEWS},
        {"tissue_force", "contact", "master"},
    ),
}


@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_gets_its_views_showing_their_entities(kind: str, tmp_path: Path) -> None:
    channels, own, _ = KINDS[kind]
    path = write_trace(tmp_path / "t.rrd", channels, events=((2, "an event"),))
    found = views(read_blueprint(path))
    expected = {**BASE_VIEWS, **own}
    assert set(found) == set(expected)
    entities = {f"/{entity}" for entity in channels} | {"/events", "/session/name"}
    for name, (cls, origin, entities_shown) in expected.items():
        view = found[name]
        assert (view["class"], view["origin"]) == (cls, origin), name
        if cls != "3D":  # the scene's entities are not this trace's (none are written here)
            assert shown(view, entities) == entities_shown, name


@pytest.mark.parametrize("kind", KINDS)
def test_the_kinds_are_the_choice_teleop_report_makes(kind: str, tmp_path: Path) -> None:
    channels, _, panels = KINDS[kind]
    path = write_trace(tmp_path / "t.rrd", channels)
    assert {panel.name for panel in report.panels_of(report.load(path))} == panels
    assert {k.name for k in kinds_of(channels)} == panels - {"tissue_force"}


def test_every_plot_spans_the_whole_session_on_sim_time(tmp_path: Path) -> None:
    channels = KINDS["teleoperated surface following"][0]
    blueprint = read_blueprint(write_trace(tmp_path / "t.rrd", channels))
    assert blueprint["/time_panel"]["TimePanelBlueprint:timeline"] == ["sim_time"]
    series = [view for view in views(blueprint).values() if view["class"] == "TimeSeries"]
    assert len(series) == 9  # the force, contact (2), master (3) and controller (3) views
    for view in series:
        # the data queried: all of sim_time; the x axis: unbounded both ways, fitted to the data
        assert view["parts"]["/VisibleTimeRanges"]["VisibleTimeRanges:ranges"] == [
            ("sim_time", "Infinite", "Infinite")
        ]
        assert view["parts"]["/TimeAxis"]["TimeAxis:view_range"] == [("Infinite", "Infinite")]


def test_the_limit_is_a_line_of_its_own_style_beside_the_three_norms(tmp_path: Path) -> None:
    blueprint = read_blueprint(write_trace(tmp_path / "t.rrd", KINDS["membrane peel"][0]))
    view = views(blueprint)["Tissue force |F| and the limit [mN]"]
    overrides = view["parts"].items()
    (style,) = (
        c
        for p, c in overrides
        if p.startswith("/ViewContents/overrides/plots/force_mN/") and "SeriesLines:names" in c
    )
    assert style["SeriesLines:names"] == [
        "sensed |F| [mN]",
        "filtered |F| [mN]",
        "tissue |F| [mN]",
        "limit [mN]",
    ]
    colours, widths = style["SeriesLines:colors"], style["SeriesLines:widths"]
    assert len(set(colours)) == 4
    assert widths[3] == max(widths) and widths.count(widths[3]) == 1  # the limit: the thickest line
    assert widths == pytest.approx([width for _, width in FORCE_STYLE])


def test_the_events_table_sits_with_the_scene_in_the_left_column(tmp_path: Path) -> None:
    blueprint = read_blueprint(write_trace(tmp_path / "t.rrd", KINDS["path tracing"][0]))
    ids = {
        view: path.removeprefix("/")
        for path, c in blueprint.items()
        for view in c.get("ViewBlueprint:display_name", [])
    }
    columns = [c for c in blueprint.values() if "ContainerBlueprint:contents" in c]
    (column,) = (c for c in columns if ids["Scene"] in c["ContainerBlueprint:contents"])
    assert column["ContainerBlueprint:contents"] == [ids["Scene"], ids["Events"]]


def test_a_trace_without_channels_opens_on_the_scene_and_the_events(tmp_path: Path) -> None:
    recorder = TraceRecorder(tmp_path / "t.rrd", TICKS, 0.001)  # as a session whose set-up failed
    recorder.event(0, "set-up failed: ...", "ERROR")
    path = recorder.close(0)
    assert set(views(read_blueprint(path))) == {"Scene", "Events"}


# --- the plot channels, by hand -----------------------------------------------------------------


def _rings(rows: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    widths = {**COMMON, **TELEOP, "tissue/peel": 4, "tissue/contact": 2, "task/path_distance": 1}
    widths["controller/clearance"] = 1
    rings = {entity: rng.normal(size=(rows, width)) * 1e-3 for entity, width in widths.items()}
    rings["tissue/force"][1] = (0.003, 0.004, 0.0)  # 5 mN
    rings["tip/force_sensed"][2, 0] = np.nan  # a dead sensor's sample
    rings["scaling/force_limit"][:] = 0.007
    return rings


def _derive(rings: dict[str, np.ndarray], plots, rows: int) -> dict[str, np.ndarray]:
    for plot in plots:
        rings[plot.entity] = np.full((rows + 2, plot.width), np.nan)  # 2 rows past the chunk
    PlotDerivation(plots, rings)(rows)
    return rings


def test_the_force_columns_are_the_norms_and_the_limit_in_millinewtons() -> None:
    rows = 6
    rings = _derive(_rings(rows + 2), (FORCE,), rows)
    force = rings["plots/force_mN"]
    for column, source in enumerate(("tip/force_sensed", "tip/force_filtered", "tissue/force")):
        expected = np.linalg.norm(rings[source][:rows], axis=1) * 1e3
        np.testing.assert_allclose(force[:rows, column], expected, rtol=1e-14)
    assert force[1, 2] == pytest.approx(5.0, rel=1e-14)
    assert np.isnan(force[2, 0])  # a NaN component: a NaN norm, not a number
    np.testing.assert_array_equal(force[:rows, 3], 7.0)
    assert np.isnan(force[rows:]).all()  # past the chunk's rows: untouched


def test_each_kinds_plots_are_their_sources_in_mm_millinewtons_and_um() -> None:
    rows = 5
    plots = plot_channels("tissue/peel", True, True) + plot_channels("tissue/contact", False, False)
    rings = _derive(_rings(rows), plots, rows)
    peel, contact = rings["tissue/peel"], rings["tissue/contact"]
    master, slave = rings["master/position"], rings["mapping/slave_in_master"]
    expected = {
        "plots/peel/length_mm": peel[:, 0] * 1e3,
        "plots/peel/tension_mN": peel[:, 2] * 1e3,
        "plots/contact/depth_mm": contact[:, 0] * 1e3,
        "plots/contact/force_mN": contact[:, 1] * 1e3,
        "plots/clearance/shaft_mm": rings["controller/clearance"][:, 0] * 1e3,
        "plots/teleop/gap_um": np.linalg.norm(master - slave, axis=1) * 1e6,
    }
    for entity, values in expected.items():
        np.testing.assert_allclose(rings[entity][:rows, 0], values, rtol=1e-14, err_msg=entity)
    np.testing.assert_allclose(rings["plots/teleop/master_mm"][:rows], master * 1e3, rtol=1e-14)
    np.testing.assert_allclose(rings["plots/teleop/slave_in_master_mm"][:rows], slave * 1e3, rtol=1e-14)


def test_a_plot_whose_source_is_missing_stays_nan() -> None:
    rows = 4
    rings = _rings(rows)
    del rings["mapping/slave_in_master"]
    rings = _derive(rings, plot_channels(None, False, True), rows)
    assert np.isnan(rings["plots/teleop/gap_um"]).all()
    assert np.isnan(rings["plots/teleop/slave_in_master_mm"]).all()
    assert np.isfinite(rings["plots/teleop/master_mm"][:rows]).all()


# --- the shipped sessions -----------------------------------------------------------------------

# Each shipped session: its kinds and its force limit (mN; NaN: it runs without limiting).
SHIPPED = {
    "membrane_peel": ({"peel", "substrate"}, 7.0),
    "skull_path_tracing": ({"path_distance"}, np.nan),
    "freehand_path_tracing": ({"path_distance"}, np.nan),
    "surface_following": ({"contact", "master"}, 20.0),
    "sinus_forbidden_region": ({"clearance"}, np.nan),
}


@pytest.mark.parametrize("session", sorted(SHIPPED))
def test_a_shipped_sessions_trace_carries_its_layout_and_plots(session: str, tmp_path: Path) -> None:
    config = load_session(ROOT / "configs" / "sessions" / f"{session}.yaml")
    path = tmp_path / f"{session}.rrd"
    run_session(config, path, duration=0.3)  # a chunk and a part of one
    channels = read_trace(path)
    kinds, limit = SHIPPED[session]
    assert {kind.name for kind in kinds_of(channels)} == kinds
    found = views(read_blueprint(path))
    entities = {f"/{entity}" for entity in channels}
    plotted = set().union(
        *(shown(view, entities) for view in found.values() if view["class"] == "TimeSeries")
    )
    assert {f"/{plot}" for plot in channels if plot.startswith("plots/")} <= plotted
    ticks, force = channels["plots/force_mN"]
    assert len(ticks) == 300
    _, tissue = channels["tissue/force"]
    np.testing.assert_allclose(force[:, 2], np.linalg.norm(tissue, axis=1) * 1e3, rtol=1e-14)
    np.testing.assert_array_equal(force[:, 3], np.full(300, limit))  # NaN equals NaN here
