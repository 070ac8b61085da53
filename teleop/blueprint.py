"""The layout a trace opens with in rerun's viewer (embedded in the file as its default blueprint).

Left, the 3D scene (`/world`) above the events table; right, the force-analysis plots, all on
the `sim_time` timeline (s) over the whole session, one quantity per view:
- the tissue force's norm with the force limit as a line of its own style (thick, amber) and the
  sensed and filtered norms beside it, in mN (`plots/force_mN/*`);
- the views of the session's kind, the same choice as `teleop report` makes from the same
  channels (teleop/report.py `PANELS`): peeled length and flap tension (a membrane), penetration
  depth and contact force (a slab or a sphere), the tip's distance to the path (path tracing),
  the shaft's clearance (anatomy boundaries), and the master with the slave mapped into its
  frame, their gap and the feedback force (teleoperation);
- the controller: solve time (us), active rows (a count) and solve status (a code), apart.
The plotted quantities in those units are the plot channels (teleop/plot_channels.py).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import rerun as rr
import rerun.blueprint as rrb

from teleop.plot_channels import CLEARANCE, CONTACT, FORCE, PATH, PEEL, TELEOP, PlotChannel, tissue_plots

TIMELINE = "sim_time"
SCENE_ORIGIN = "/world"  # where the 3D scene lives (the scene's writer logs under it)
EVENTS_ORIGIN = "/events"
# The force view's lines (the columns of `plots/force_mN`): colour (RGB) and width (UI points).
# The limit is thick and amber, apart from the force curves (grey noisy sensed, blue filtered,
# red true tissue force) and visible on light and dark themes alike.
FORCE_STYLE = (((150, 150, 150), 0.75), ((31, 119, 180), 1.25), ((214, 39, 40), 1.75), ((230, 159, 0), 3.5))
COLOURS = ((214, 39, 40), (44, 160, 44), (31, 119, 180))  # x, y, z


def whole_session() -> rrb.VisibleTimeRange:
    """The data a view queries: every sample of the session, not a window around the cursor."""
    everything = rrb.TimeRangeBoundary.infinite()
    return rrb.VisibleTimeRange(TIMELINE, start=everything, end=everything)


def time_axis() -> rrb.TimeAxis:
    """The x axis over the whole session: an unbounded view range fits it to the data."""
    everything = rrb.TimeRangeBoundary.infinite()
    return rrb.TimeAxis(view_range=rrb.TimeRange(start=everything, end=everything))


def _lines(plot: PlotChannel, colours: tuple, width: float = 1.25) -> rr.SeriesLines:
    return rr.SeriesLines(colors=list(colours), widths=[width] * len(colours), names=list(plot.names))


def series_view(
    name: str,
    origin: str,
    styled: Iterable[tuple[str, rr.SeriesLines]] = (),
    legend: str | None = None,
    **kwargs,
) -> rrb.TimeSeriesView:
    """A time-series view over the whole session; `styled`: (entity, its lines' style);
    `legend`: the corner of its legend (None: no legend, the view's name says what it shows)."""
    overrides = {f"/{entity}": lines.visualizer() for entity, lines in styled}
    shown = rrb.PlotLegend(visible=False) if legend is None else rrb.PlotLegend(corner=legend, visible=True)
    return rrb.TimeSeriesView(
        name=name,
        origin=origin,
        axis_x=time_axis(),
        time_ranges=whole_session(),
        overrides=overrides or None,
        plot_legend=shown,
        **kwargs,
    )


def plot_view(name: str, plot: PlotChannel, colours: tuple = ((214, 39, 40),)) -> rrb.TimeSeriesView:
    return series_view(name, f"/{plot.entity}", [(plot.entity, _lines(plot, colours))])


def force_view() -> rrb.TimeSeriesView:
    colours, widths = zip(*FORCE_STYLE, strict=True)
    lines = rr.SeriesLines(colors=list(colours), widths=list(widths), names=list(FORCE.names))
    name = "Tissue force |F| and the limit [mN]"
    return series_view(name, f"/{FORCE.entity}", [(FORCE.entity, lines)], legend="RightBottom")


def peel_views() -> list:
    length, tension = PEEL
    return [
        plot_view("Peeled length [mm]", length, ((44, 160, 44),)),
        plot_view("Flap tension [mN]", tension, ((214, 39, 40),)),
    ]


def contact_views() -> list:
    depth, force = CONTACT
    return [
        plot_view("Penetration depth [mm]", depth, ((140, 86, 75),)),
        plot_view("Contact normal force [mN]", force, ((214, 39, 40),)),
    ]


def substrate_views() -> list:
    """A membrane's substrate (the retina under it): its depth and normal force, as a contact's."""
    depth, force = tissue_plots("tissue/substrate")
    return [
        plot_view("Substrate depth [mm]", depth, ((140, 86, 75),)),
        plot_view("Substrate normal force [mN]", force, ((214, 39, 40),)),
    ]


def path_views() -> list:
    return [plot_view("Tip to path [mm]", PATH[0], ((148, 103, 189),))]


def clearance_views() -> list:
    return [plot_view("Shaft clearance to the anatomy [mm]", CLEARANCE[0], ((31, 119, 180),))]


def master_views() -> list:
    master, slave, gap = TELEOP
    positions = series_view(
        "Master, mapped slave x y z [mm]",  # x y z red green blue; the slave's lines thinner
        "/plots/teleop",
        [(master.entity, _lines(master, COLOURS, 2.0)), (slave.entity, _lines(slave, COLOURS, 0.75))],
        contents=[f"+ /{master.entity}", f"+ /{slave.entity}"],
    )
    feedback = rr.SeriesLines(colors=list(COLOURS), names=["fx", "fy", "fz"])
    return [
        positions,
        plot_view("Master-slave gap [um]", gap, ((127, 127, 127),)),
        series_view(
            "Master feedback x y z [N]",
            "/master/feedback_force",
            [("master/feedback_force", feedback)],
        ),
    ]


def controller_views() -> list:
    return [
        series_view("Solve time [us]", "/controller/solve_us"),
        series_view("Active rows [count]", "/controller/active_rows"),
        series_view(
            "Status [0 ok, 1 relaxed, 2 held]",
            "/controller/status",
            axis_y=rrb.ScalarAxis(range=(-0.1, 2.1), zoom_lock=False),
        ),
    ]


@dataclass(frozen=True)
class Kind:
    """A session kind: marked by `channels` (those of its `teleop report` panel `name`); its views."""

    name: str
    channels: tuple[str, ...]
    views: Callable[[], list]


KINDS = (
    Kind("peel", ("tissue/peel",), peel_views),
    Kind("contact", ("tissue/contact",), contact_views),
    Kind("substrate", ("tissue/substrate",), substrate_views),
    Kind("path_distance", ("task/path_distance",), path_views),
    Kind("clearance", ("controller/clearance",), clearance_views),
    Kind("master", ("master/position", "master/feedback_force", "mapping/slave_in_master"), master_views),
)


def kinds_of(channels: Iterable[str]) -> list[Kind]:
    """The kinds whose channels a trace has all of (a teleoperated slab session: contact and master)."""
    present = set(channels)
    return [kind for kind in KINDS if all(entity in present for entity in kind.channels)]


def _plots(channels: set[str]) -> list:
    """The right column: the force view, the kind's views (a row of up to three), the controller's."""
    rows, shares = [], []
    if FORCE.entity in channels:
        rows.append(force_view())
        shares.append(3.0)
    views = [view for kind in kinds_of(channels) for view in kind.views()]
    if views:
        columns = len(views) if len(views) <= 3 else 3
        rows.append(rrb.Grid(*views, grid_columns=columns))
        shares.append(2.0 * -(-len(views) // columns))
    if "controller/solve_us" in channels:
        rows.append(rrb.Horizontal(*controller_views()))
        shares.append(1.6)
    return [rrb.Vertical(*rows, row_shares=shares)] if rows else []


def force_analysis_blueprint(channels: Iterable[str] = ()) -> rrb.Blueprint:
    """The layout of a trace whose recorded channels are `channels` (entity paths, no leading
    '/'): without any (a session whose set-up failed), the scene and the events alone."""
    channels = set(channels)
    left = rrb.Vertical(
        rrb.Spatial3DView(name="Scene", origin=SCENE_ORIGIN),
        rrb.TextLogView(name="Events", origin=EVENTS_ORIGIN),
        row_shares=[3, 2],
    )
    plots = _plots(channels)
    root = rrb.Horizontal(left, *plots, column_shares=[2, 3]) if plots else left
    return rrb.Blueprint(
        root,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="paused"),
    )
