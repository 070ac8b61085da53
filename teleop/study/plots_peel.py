"""The `outline` plot kind (docs/study_circular_peel.md, seed slide 97): the peeled edge of each
condition's kept trace, a panel per level of the plot's `x` factor (pooled over the others:
the first kept trace of the level), drawn in the substrate plane with the tip's path and the
intended circle (the operator's traced path's least-squares circle), in mm. The edge is the
steering front's position in `tissue/peel` (columns 5-7), sampled as the metric samples it
(teleop/study/metrics_peel.py)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from core.config import ConfigError
from teleop.study.metrics_peel import FRONT_COLUMNS, fit_circle, outline, steering_tissue
from teleop.study.units import shown_in_rows

MM = 1e3
CIRCLE_POINTS = 181


def check_outline_plots(study) -> None:
    """Refuse, at study load, an outline plot it cannot draw: one with a hue or a facet (a panel
    is one trace: nothing to split), or a study with a condition whose session has no steering
    membrane (no front to draw; it would fail only after every trial ran)."""
    from teleop.session.config import load_session_document

    for index, spec in enumerate(study.plots):
        if spec.kind != "outline":
            continue
        for axis in ("hue", "facet"):
            if getattr(spec, axis) is not None:
                raise ConfigError(
                    study.file, f"plots[{index}].{axis}", getattr(spec, axis), "none on an outline plot"
                )
        for condition in study.conditions:
            config = load_session_document(study.document(condition, None), condition.base, admit=False)
            if steering_tissue(config.sim) is None:
                raise ConfigError(
                    study.file, f"plots[{index}].kind", "outline",
                    f"a plot kind its sessions can draw: condition {condition.name}'s session has no"
                    " unnamed membrane with a steering front (sim.tissue.path.steer)",
                )  # fmt: skip


def _traced(rows: Sequence[Mapping], factor: str, level: str) -> Mapping | None:
    """The first ok row of the level that kept its trace."""
    for row in rows:
        kept = row["status"] == "ok" and row.get(factor) == level and row.get("trace")
        if kept and Path(row["trace"]).exists():
            return row
    return None


def _intended(study, condition: str) -> tuple[np.ndarray, float] | None:
    """The intended circle of a condition's session: its first trace_path's least-squares circle."""
    from teleop.session.config import load_session_document

    for spec in study.conditions:
        if spec.name == condition:
            config = load_session_document(study.document(spec, None), spec.base, admit=False)
            for step in config.script.steps:
                if step.kind == "trace_path" and not step.wire and len(step.points) >= 3:
                    return fit_circle(np.asarray(step.points, dtype=float)[:, :2])
    return None


def _panel(axis, row: Mapping, circle) -> bool:
    """Draw the kept trace's edge, tip path and intended circle; False (a note drawn instead)
    when the trace has no steering front's record (no `tissue/peel` of its columns)."""
    from teleop.trace import read_trace

    channels = read_trace(row["trace"])
    peel = np.asarray(channels["tissue/peel"][1], dtype=float) if "tissue/peel" in channels else None
    if peel is None or peel.ndim != 2 or peel.shape[1] < FRONT_COLUMNS.stop or not len(peel):
        axis.text(0.5, 0.5, "no steering front", transform=axis.transAxes, ha="center", va="center")
        return False
    if "tip/position" in channels:
        tip = np.asarray(channels["tip/position"][1], dtype=float).reshape(-1, 3)
        axis.plot(tip[:, 0] * MM, tip[:, 1] * MM, color="0.6", lw=0.8, label="tip")
    edge = outline(peel) * MM
    axis.plot(edge[:, 0], edge[:, 1], color="C3", lw=2.0, label="peeled edge (front)")
    axis.plot(*edge[0], "o", color="C3", ms=5)
    if circle is not None and np.isfinite(circle[1]):
        angle = np.linspace(0.0, 2.0 * np.pi, CIRCLE_POINTS)
        (cx, cy), radius = circle
        axis.plot(
            (cx + radius * np.cos(angle)) * MM,
            (cy + radius * np.sin(angle)) * MM,
            "--",
            color="C0",
            lw=1.0,
            label="intended circle",
        )
        axis.plot(cx * MM, cy * MM, "+", color="C0", ms=8)
    return True


def outline_plot(study, rows: Sequence[Mapping], spec, path: Path) -> Path:
    """A panel per level of `spec.x`: the peeled edge, the tip's path and the intended circle
    (x, y in mm, equal axes), titled with the level's `spec.metric` of the drawn trial."""
    import matplotlib.pyplot as plt

    from teleop.study.plots import STYLE, factor_levels, legend, note_empty, save_figure

    levels = factor_levels(study, spec.x)
    show = shown_in_rows(spec.metric, rows)
    with plt.rc_context(STYLE):
        figure, axes = plt.subplots(1, len(levels), figsize=(4.6 * len(levels), 4.8), squeeze=False)
        for axis, level in zip(axes[0], levels, strict=True):
            row = _traced(rows, spec.x, level)
            if row is None:
                note_empty(axis, rows)
                axis.set_title(f"{spec.x} = {level}")
                continue
            if not _panel(axis, row, _intended(study, row["condition"])):
                axis.set_title(f"{spec.x} = {level} (seed {row['seed']})", fontsize=10)
                continue
            value = row.get(spec.metric)
            figure_text = (
                "" if value is None else f"\n{show.label(spec.metric)} {float(value) * show.factor:.4g}"
            )
            axis.set_title(f"{spec.x} = {level} (seed {row['seed']}){figure_text}", fontsize=10)
            axis.set(xlabel="x [mm]", ylabel="y [mm]", aspect="equal")
            axis.grid(alpha=0.3)
            legend(axis, loc="lower left", fontsize=8)
        figure.suptitle(f"peeled outline per {spec.x} ({study.name})")
    return save_figure(figure, path)
