"""`teleop report`: read a trace back, plot the panels its channels call for and summarize them.

A panel is one drawing function and one figures function; `PANELS` says which channels each
needs, and a trace gets every panel whose channels it has: the tissue force with the limit (every
trace with ticks), force vs peel displacement (`tissue/peel`: a membrane), contact depth and force
(`tissue/contact`: a slab or a sphere), the tip's distance to the path (`task/path_distance`:
path tracing), the shaft's clearance to the anatomy (`controller/clearance`: the sinus) and the
master with the slave mapped into its frame (teleoperation). The summary adds the figures of the
panels drawn. Figures skip NaN samples (a channel is NaN on the ticks it was not computed); a
figure of a channel with no finite sample is None (JSON null), never NaN.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from teleop.trace import TraceReadError, read_events, read_trace

TICK_S = 0.001  # s: the session's tick, which a trace's `tick` timeline counts (teleop.session.TICK_S)
Figures = dict[str, float | int | None]


@dataclass(frozen=True)
class Trace:
    """A trace read back: entity path -> (ticks, values (N, k)), the events, the tick (s)."""

    path: Path
    channels: dict[str, tuple[np.ndarray, np.ndarray]]
    events: list[tuple[int, str]]
    dt: float = TICK_S

    def values(self, entity: str) -> np.ndarray:
        return self.channels[entity][1]

    def time(self, entity: str) -> np.ndarray:
        """The sample times of a channel (s)."""
        return self.channels[entity][0] * self.dt

    @property
    def ticks(self) -> int:
        return max((len(ticks) for ticks, _ in self.channels.values()), default=0)


def load(path: str | Path, dt: float = TICK_S) -> Trace:
    """A trace of ours. A session that failed in its set-up leaves one with no ticks but with its
    error event; a recording with neither channels nor events is not ours (TraceReadError)."""
    path = Path(path)
    channels, events = read_trace(path), read_events(path)
    if not channels and not events:
        raise TraceReadError(path, "no channels and no events")
    return Trace(path, channels, events, dt)


def _finite(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float).ravel()
    return values[np.isfinite(values)]


def _max(values: np.ndarray) -> float | None:
    finite = _finite(values)
    return float(finite.max()) if finite.size else None


def _min(values: np.ndarray) -> float | None:
    finite = _finite(values)
    return float(finite.min()) if finite.size else None


def _mean_sd(values: np.ndarray) -> tuple[float | None, float | None]:
    """Mean and population standard deviation (ddof 0) of the finite samples."""
    finite = _finite(values)
    return (float(finite.mean()), float(finite.std())) if finite.size else (None, None)


def force_limit(trace: Trace) -> float | None:
    """The tip force limit (N) the session ran with; None when it ran without limiting (NaN)."""
    if "scaling/force_limit" not in trace.channels:
        return None
    value = _finite(trace.values("scaling/force_limit"))
    return float(value[0]) if value.size else None


# --- tissue force with the limit (every trace) -------------------------------------------------


def draw_tissue_force(trace: Trace, figure: Figure) -> None:
    axis = figure.subplots()
    time = trace.time("tissue/force")
    for entity, style in (
        ("tip/force_sensed", {"color": "0.75", "lw": 0.6, "label": "sensed |F| (noisy)"}),
        ("tip/force_filtered", {"color": "tab:blue", "lw": 1.0, "label": "filtered |F|"}),
        ("tissue/force", {"color": "tab:red", "lw": 1.2, "label": "true tissue |F|"}),
    ):
        if entity in trace.channels:
            axis.plot(trace.time(entity), np.linalg.norm(trace.values(entity), axis=1) * 1e3, **style)
    limit = force_limit(trace)
    if limit is not None:
        axis.axhline(limit * 1e3, color="k", ls="--", lw=1.0, label=f"limit {limit * 1e3:g} mN")
    for tick, text in trace.events:
        axis.axvline(tick * trace.dt, color="tab:orange", lw=0.8)
        axis.annotate(text, (tick * trace.dt, axis.get_ylim()[1] * 0.95), fontsize=7, rotation=90, va="top")
    axis.set(xlabel="time [s]", ylabel="force [mN]", title=f"Tissue force: {trace.path.stem}")
    if len(time) > 1:
        axis.set_xlim(time[0], time[-1])
    axis.legend(loc="upper left", fontsize=8)
    axis.grid(alpha=0.3)


def tissue_force_figures(trace: Trace) -> Figures:
    return {
        "peak_tissue_force_n": _max(np.linalg.norm(trace.values("tissue/force"), axis=1)),
        "tip_force_limit_n": force_limit(trace),
    }


# --- force vs peel displacement (membrane) -----------------------------------------------------
# `tissue/peel` columns: peeled length (m), peeled area (m^2), flap tension (N), tears.


def draw_peel(trace: Trace, figure: Figure) -> None:
    axis = figure.subplots()
    peel = trace.values("tissue/peel")
    axis.plot(peel[:, 0] * 1e3, peel[:, 2] * 1e3, color="tab:green")
    axis.set(
        xlabel="peel front displacement [mm]", ylabel="flap tension [mN]", title="Force vs peel displacement"
    )
    axis.grid(alpha=0.3)


def peel_figures(trace: Trace) -> Figures:
    peel = trace.values("tissue/peel")
    tears = _max(peel[:, 3])
    return {
        "peeled_length_m": _max(peel[:, 0]),
        "peeled_area_m2": _max(peel[:, 1]),
        "peak_tension_n": _max(peel[:, 2]),
        "tears": None if tears is None else int(tears),
    }


# --- contact depth and force (slab, sphere) ----------------------------------------------------
# `tissue/contact` columns: penetration depth (m, > 0 inside), normal force (N).


def draw_contact(trace: Trace, figure: Figure) -> None:
    depth_axis, force_axis = figure.subplots(2, 1, sharex=True)
    time, contact = trace.time("tissue/contact"), trace.values("tissue/contact")
    depth_axis.plot(time, contact[:, 0] * 1e3, color="tab:brown")
    depth_axis.axhline(0.0, color="k", lw=1.0)  # the surface: below it, out of contact
    depth_axis.set(ylabel="depth [mm]", title="Contact depth and force")
    force_axis.plot(time, contact[:, 1] * 1e3, color="tab:red")
    force_axis.set(xlabel="time [s]", ylabel="force [mN]")
    for axis in (depth_axis, force_axis):
        axis.grid(alpha=0.3)


def contact_figures(trace: Trace) -> Figures:
    contact = trace.values("tissue/contact")
    return {"max_contact_depth_m": _max(contact[:, 0]), "peak_contact_force_n": _max(contact[:, 1])}


# --- tip distance to the path (path tracing) ---------------------------------------------------


def draw_path_distance(trace: Trace, figure: Figure) -> None:
    axis = figure.subplots()
    time, distance = trace.time("task/path_distance"), trace.values("task/path_distance")[:, 0]
    finite = distance[np.isfinite(distance)]
    peak = f" (max {finite.max() * 1e3:.3f} mm)" if len(finite) else ""
    axis.plot(time, distance * 1e3, color="tab:purple", lw=1.0, label=f"tip to path{peak}")
    mean, sd = _mean_sd(distance)
    if mean is not None and sd is not None:
        axis.axhline(mean * 1e3, color="k", ls="--", lw=1.0, label=f"mean {mean * 1e3:.3f} mm")
        axis.axhspan(
            (mean - sd) * 1e3, (mean + sd) * 1e3, color="k", alpha=0.1, label=f"SD {sd * 1e3:.3f} mm"
        )
    axis.set(xlabel="time [s]", ylabel="distance [mm]", title="Tip distance to the path")
    axis.legend(loc="lower right", fontsize=8)
    axis.grid(alpha=0.3)


def path_distance_figures(trace: Trace) -> Figures:
    distance = trace.values("task/path_distance")[:, 0]
    mean, sd = _mean_sd(distance)
    return {"path_distance_mean_m": mean, "path_distance_sd_m": sd, "path_distance_max_m": _max(distance)}


# --- shaft clearance to the anatomy (sinus) ----------------------------------------------------


def draw_clearance(trace: Trace, figure: Figure) -> None:
    axis = figure.subplots()
    axis.plot(trace.time("controller/clearance"), trace.values("controller/clearance")[:, 0] * 1e3)
    axis.axhline(0.0, color="k", lw=1.0, label="anatomy wall")
    axis.set(xlabel="time [s]", ylabel="clearance [mm]", title="Shaft clearance to the anatomy")
    axis.legend(loc="upper right", fontsize=8)
    axis.grid(alpha=0.3)


def clearance_figures(trace: Trace) -> Figures:
    clearance = trace.values("controller/clearance")[:, 0]
    return {"min_clearance_m": _min(clearance), "mean_clearance_m": _mean_sd(clearance)[0]}


# --- master and the slave mapped into its frame (teleoperation) --------------------------------


def draw_master(trace: Trace, figure: Figure) -> None:
    position_axis, force_axis = figure.subplots(2, 1, sharex=True)
    time = trace.time("master/position")
    master, slave = trace.values("master/position"), trace.values("mapping/slave_in_master")
    for column, (name, color) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True)):
        position_axis.plot(time, master[:, column] * 1e3, color=color, lw=1.0, label=f"master {name}")
        slave_time = trace.time("mapping/slave_in_master")
        position_axis.plot(
            slave_time, slave[:, column] * 1e3, color=color, ls="--", lw=1.0, label=f"slave {name}"
        )
        force = trace.values("master/feedback_force")[:, column]
        force_axis.plot(trace.time("master/feedback_force"), force, color=color, lw=1.0, label=f"f{name}")
    position_axis.set(
        ylabel="position [mm]", title="Master, and the slave mapped into the master frame (dashed)"
    )
    force_axis.set(xlabel="time [s]", ylabel="feedback force [N]")
    for axis in (position_axis, force_axis):
        axis.legend(loc="upper right", fontsize=7, ncol=3)
        axis.grid(alpha=0.3)


def master_figures(trace: Trace) -> Figures:
    master, slave = trace.values("master/position"), trace.values("mapping/slave_in_master")
    gap = np.linalg.norm(master - slave, axis=1) if len(master) == len(slave) else np.zeros(0)
    return {
        "master_slave_gap_mean_m": _mean_sd(gap)[0],
        "master_slave_gap_max_m": _max(gap),
        "peak_feedback_force_n": _max(np.linalg.norm(trace.values("master/feedback_force"), axis=1)),
    }


@dataclass(frozen=True)
class Panel:
    """One PNG (`<stem>_<name>.png`, `size` in inches) drawn when a trace has all of `channels`."""

    name: str
    channels: tuple[str, ...]
    size: tuple[float, float]
    draw: Callable[[Trace, Figure], None]
    figures: Callable[[Trace], Figures]


PANELS = (
    Panel("tissue_force", ("tissue/force",), (9, 4.5), draw_tissue_force, tissue_force_figures),
    Panel("peel", ("tissue/peel",), (6, 4.5), draw_peel, peel_figures),
    Panel("contact", ("tissue/contact",), (9, 5), draw_contact, contact_figures),
    Panel("path_distance", ("task/path_distance",), (9, 3.5), draw_path_distance, path_distance_figures),
    Panel("clearance", ("controller/clearance",), (9, 3.5), draw_clearance, clearance_figures),
    Panel(
        "master",
        ("master/position", "master/feedback_force", "mapping/slave_in_master"),
        (9, 6),
        draw_master,
        master_figures,
    ),
)


def panels_of(trace: Trace) -> list[Panel]:
    return [panel for panel in PANELS if all(entity in trace.channels for entity in panel.channels)]


def summary_of(trace: Trace) -> dict:
    summary: dict = {"trace": str(trace.path), "ticks": trace.ticks, "events": len(trace.events)}
    for panel in panels_of(trace):
        summary.update(panel.figures(trace))
    return summary


def plot(trace: Trace, output: str | Path) -> list[Path]:
    """The PNG of every panel of the trace, named after `output` (a stem); their paths."""
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    files = []
    for panel in panels_of(trace):
        figure = plt.figure(figsize=panel.size)
        try:
            panel.draw(trace, figure)
            figure.tight_layout()
            files.append(output.with_name(f"{output.name}_{panel.name}.png"))
            figure.savefig(files[-1], dpi=110)
        finally:
            plt.close(figure)
    return files


def summarize(path: str | Path) -> dict:
    return summary_of(load(path))


def write_report(path: str | Path, output: str | Path) -> list[Path]:
    return plot(load(path), output)
