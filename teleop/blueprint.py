"""The layout a trace opens with in rerun's viewer (embedded in the file as its blueprint)."""

from __future__ import annotations

import rerun.blueprint as rrb


def force_analysis_blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Grid(
            rrb.TimeSeriesView(name="Tissue force [N]", origin="/tissue/force"),
            rrb.TimeSeriesView(name="Tip force sensed [N]", origin="/tip/force_sensed"),
            rrb.TimeSeriesView(name="Tip force filtered [N]", origin="/tip/force_filtered"),
            rrb.TimeSeriesView(name="Hand wrench [N, N m]", origin="/hand/wrench"),
            rrb.TimeSeriesView(name="Peel", origin="/tissue/peel"),
            rrb.TimeSeriesView(name="Contact", origin="/tissue/contact"),
            rrb.TimeSeriesView(name="Controller", origin="/controller"),
            rrb.TextLogView(name="Events", origin="/events"),
            grid_columns=2,
        ),
        collapse_panels=True,
    )
