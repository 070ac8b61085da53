"""`teleop report`: read a trace back, plot the panels its channels call for and summarize them.

A panel is one drawing function and one figures function; `PANELS` says which channels each
needs, and a trace gets every panel whose channels it has: the tissue force with the limit (every
trace with ticks), force vs peel displacement (`tissue/peel`: a membrane), contact depth and force
(`tissue/contact`: a slab or a sphere), the tip's distance to the path (`task/path_distance`:
path tracing), the shaft's clearance to the anatomy (`controller/clearance`: the sinus) and the
master with the slave mapped into its frame and the gap between them (teleoperation). Legends sit
right of their plots, off the data; events are numbered lines listed under the force panel. The
summary adds the figures of the panels drawn. Figures skip NaN samples (a channel is NaN on the
ticks it was not computed); a figure of a channel with no finite sample is None (JSON null), never
NaN.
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

from teleop.trace import TraceReadError, read_events, read_session_name, read_trace

TICK_S = 0.001  # s: the session's tick, which a trace's `tick` timeline counts (teleop.session.TICK_S)
Figures = dict[str, float | int | None]


@dataclass(frozen=True)
class Trace:
    """A trace read back: entity path -> (ticks, values (N, k)), the events, the tick (s) and
    the name of the session that wrote it (None when the trace does not record one); `cut`: the
    file was cut short (its run killed, or the file truncated): these are its complete chunks."""

    path: Path
    channels: dict[str, tuple[np.ndarray, np.ndarray]]
    events: list[tuple[int, str]]
    dt: float = TICK_S
    session: str | None = None
    cut: bool = False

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
    return Trace(path, channels, events, dt, read_session_name(path), channels.cut)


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
    """The tip force limit (N) the session was held to (also a run without limiting, which the
    supervisor watches against the file's limit); None when it had none (NaN)."""
    if "scaling/force_limit" not in trace.channels:
        return None
    value = _finite(trace.values("scaling/force_limit"))
    return float(value[0]) if value.size else None


def _legend_outside(axis, fontsize: int = 8) -> None:
    """The legend right of the plot, where it hides no data."""
    axis.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=fontsize, borderaxespad=0.0)


def _time_axis(axis, time: np.ndarray) -> None:
    """A time axis spanning the data, the legend outside, a light grid."""
    if len(time) > 1:
        axis.set_xlim(time[0], time[-1])
    _legend_outside(axis)
    axis.grid(alpha=0.3)


# --- tissue force with the limit (every trace) -------------------------------------------------


EVENT_FONT = 7.0  # pt: the event numbers above the plot and the event list below it
EVENT_STEP = 9.0  # pt: the height of one row of event numbers
EVENT_MERGE_PT = 4.0  # pt: events closer share one number label (their lines are one line to the eye)
EVENT_LIST_LINE = 0.15  # in: one line of the event list
EVENT_LIST_MAX = 24  # events listed; beyond, the list says how many more there are


def _label_width(text: str, axis_width_in: float) -> float:
    """A generous estimate of a label's width as a fraction of the axis width: 0.7 em a
    character and 4 pt of space, so labels set this far apart do not touch when drawn."""
    return (len(text) * 0.7 * EVENT_FONT + 4.0) / (axis_width_in * 72.0)


def event_labels(times: np.ndarray, span: tuple[float, float], axis_width_in: float) -> list[tuple]:
    """The number labels of events at `times` (s, sorted) on an axis showing `span` (s):
    (time, text, row) each. Events closer than EVENT_MERGE_PT share one label ("2-4"); a label
    that would touch one before it goes on the lowest row above where it does not."""
    start, stop = span
    scale = 1.0 / max(stop - start, 1e-12)
    clusters: list[list[int]] = []
    for index, time in enumerate(times):
        if clusters and (time - times[clusters[-1][-1]]) * scale * axis_width_in * 72.0 < EVENT_MERGE_PT:
            clusters[-1].append(index)
        else:
            clusters.append([index])
    labels, row_ends = [], []  # row_ends: the right edge (axis fraction) of each row's last label
    for cluster in clusters:
        first, last = cluster[0] + 1, cluster[-1] + 1
        text = str(first) if first == last else f"{first}-{last}"
        centre, half = (times[cluster[0]] - start) * scale, _label_width(text, axis_width_in) / 2
        row = next((r for r, end in enumerate(row_ends) if end < centre - half), len(row_ends))
        if row == len(row_ends):
            row_ends.append(centre + half)
        row_ends[row] = centre + half
        labels.append((float(times[cluster[0]]), text, row))
    return labels


def event_list(events: list[tuple[int, str]], dt: float, width_in: float) -> list[str]:
    """The list under the plot, `width_in` wide: a column per 8 events, as many (at most 3) as
    leave 44 characters each (a monospace character is 0.62 em), lines cut to their column."""
    shown = min(len(events), EVENT_LIST_MAX)
    characters = int(width_in * 72.0 / (0.62 * EVENT_FONT))
    columns = max(1, min(3, -(-shown // 8), characters // 44))
    width = characters // columns - 2  # 2 characters between columns
    lines = [f"{number:>2} {tick * dt:7.3f} s  {text}" for number, (tick, text) in enumerate(events, start=1)]
    if len(events) > EVENT_LIST_MAX:
        lines[shown - 1] = f"... and {len(events) - shown + 1} more (the trace's Events view)"
    lines = [line if len(line) <= width else line[: width - 3] + "..." for line in lines[:shown]]
    rows = -(-shown // columns)
    return ["\n".join(lines[start : start + rows]) for start in range(0, shown, rows)]


def draw_events(trace: Trace, axis, list_axis, columns: list[str]) -> None:
    """The events as numbered lines on `axis`, numbers above it, and their list on `list_axis`."""
    times = np.array([tick * trace.dt for tick, _ in trace.events])
    for time in times:
        axis.axvline(time, color="tab:orange", lw=0.8)
    width_in = axis.get_position().width * axis.figure.get_figwidth()
    labels = event_labels(times, axis.get_xlim(), width_in)
    for time, text, row in labels:
        axis.annotate(
            text,
            (time, 1.0),
            xycoords=axis.get_xaxis_transform(),
            xytext=(0.0, 2.0 + row * EVENT_STEP),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize=EVENT_FONT,
            color="tab:orange",
            annotation_clip=False,
        )
    rows = 1 + max((row for _, _, row in labels), default=-1)
    axis.set_title(axis.get_title(), pad=4.0 + rows * EVENT_STEP)
    list_axis.axis("off")
    for index, column in enumerate(columns):
        list_axis.text(
            index / len(columns), 1.0, column, va="top", ha="left", fontsize=EVENT_FONT, family="monospace"
        )


def draw_tissue_force(trace: Trace, figure: Figure) -> None:
    """The force on the tissue against the limit; the events as numbered lines, listed below.
    The legend is outside the plot, right of it, so it never covers a curve."""
    if trace.events:
        # The list is as wide as the plot: the figure less its margins and the legend, about 0.7.
        columns = event_list(trace.events, trace.dt, 0.7 * figure.get_figwidth())
        list_height = (columns[0].count("\n") + 1) * EVENT_LIST_LINE + 0.1
        figure.set_figheight(figure.get_figheight() + list_height)
        axis, list_axis = figure.subplots(
            2, 1, height_ratios=(figure.get_figheight() - list_height, list_height)
        )
    else:
        axis, list_axis, columns = figure.subplots(), None, []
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
    title = f"Tissue force: {trace.session}" if trace.session else "Tissue force"
    axis.set(xlabel="time [s]", ylabel="force [mN]", title=title)
    _time_axis(axis, time)
    if list_axis is not None:
        figure.tight_layout()  # the axis' final width, which the event numbers are spaced by
        draw_events(trace, axis, list_axis, columns)


def tissue_force_figures(trace: Trace) -> Figures:
    return {
        "peak_tissue_force_n": _max(np.linalg.norm(trace.values("tissue/force"), axis=1)),
        "tip_force_limit_n": force_limit(trace),
    }


# --- force vs peel displacement (membrane) -----------------------------------------------------
# `tissue/peel` columns: peeled length (m), peeled area (m^2), flap tension (N), tears.


PEEL_MIN_M = 1e-6  # m: a peel front that moved less has not peeled; its tension is shown in time


def draw_peel(trace: Trace, figure: Figure) -> None:
    """Flap tension against the peel front's displacement; before the front has moved 1 um,
    tension against time (a curve over a zero-width displacement range is one vertical line)."""
    axis = figure.subplots()
    peel = trace.values("tissue/peel")
    length = _finite(peel[:, 0])
    if length.size and np.ptp(length) >= PEEL_MIN_M:
        axis.plot(peel[:, 0] * 1e3, peel[:, 2] * 1e3, color="tab:green")
        axis.set(xlabel="peel front displacement [mm]", title="Force vs peel displacement")
    else:
        time = trace.time("tissue/peel")
        axis.plot(time, peel[:, 2] * 1e3, color="tab:green")
        if len(time) > 1:
            axis.set_xlim(time[0], time[-1])
        axis.set(xlabel="time [s]", title="Flap tension: no peel yet (front moved < 1 um)")
    axis.set(ylabel="flap tension [mN]")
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
    _time_axis(axis, time)


def path_distance_figures(trace: Trace) -> Figures:
    distance = trace.values("task/path_distance")[:, 0]
    mean, sd = _mean_sd(distance)
    return {"path_distance_mean_m": mean, "path_distance_sd_m": sd, "path_distance_max_m": _max(distance)}


# --- shaft clearance to the anatomy (sinus) ----------------------------------------------------


def draw_clearance(trace: Trace, figure: Figure) -> None:
    """The clearance with the wall at 0 and its minimum marked and labelled (value, time). The
    margin the boundary keeps is not in the trace, so the curve's floor above 0 is not drawn."""
    axis = figure.subplots()
    time, clearance = trace.time("controller/clearance"), trace.values("controller/clearance")[:, 0]
    axis.plot(time, clearance * 1e3, color="tab:blue", label="shaft clearance")
    axis.axhline(0.0, color="k", lw=1.0, label="anatomy wall")
    if np.isfinite(clearance).any():
        lowest = int(np.nanargmin(clearance))
        at, value = float(time[lowest]), float(clearance[lowest])
        axis.plot([at], [value * 1e3], "v", color="tab:red", label="minimum")
        right_half = at > (time[0] + time[-1]) / 2
        axis.annotate(
            f"min {value * 1e3:.3f} mm at {at:.3f} s",
            (at, value * 1e3),
            xytext=(-12.0 if right_half else 12.0, -16.0),
            textcoords="offset points",
            ha="right" if right_half else "left",
            va="top",
            fontsize=8,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.6", "alpha": 0.9},
        )
    axis.set(xlabel="time [s]", ylabel="clearance [mm]", title="Shaft clearance to the anatomy")
    _time_axis(axis, time)


def clearance_figures(trace: Trace) -> Figures:
    clearance = trace.values("controller/clearance")[:, 0]
    return {"min_clearance_m": _min(clearance), "mean_clearance_m": _mean_sd(clearance)[0]}


# --- master and the slave mapped into its frame (teleoperation) --------------------------------


def master_slave_gap(trace: Trace) -> tuple[np.ndarray, np.ndarray]:
    """|p_master - slave_in_master| (m) on the ticks both channels have, and those times (s)."""
    master_ticks, master = trace.channels["master/position"]
    slave_ticks, slave = trace.channels["mapping/slave_in_master"]
    ticks, in_master, in_slave = np.intersect1d(master_ticks, slave_ticks, return_indices=True)
    return ticks * trace.dt, np.linalg.norm(master[in_master] - slave[in_slave], axis=1)


def gap_unit(gap: np.ndarray) -> tuple[str, float]:
    """um while the gap stays under 1 mm, else mm: (unit, factor from m)."""
    peak = _max(gap)
    return ("um", 1e6) if peak is None or peak < 1e-3 else ("mm", 1e3)


def draw_master(trace: Trace, figure: Figure) -> None:
    """Master and mapped slave positions, the gap between them (the two curves are within a few
    um of each other, so only the gap shows it) and the feedback force; legends right of the plots."""
    position_axis, gap_axis, force_axis = figure.subplots(3, 1, sharex=True, height_ratios=(3, 2, 3))
    time = trace.time("master/position")
    master, slave = trace.values("master/position"), trace.values("mapping/slave_in_master")
    slave_time = trace.time("mapping/slave_in_master")
    for column, (name, color) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True)):
        position_axis.plot(time, master[:, column] * 1e3, color=color, lw=1.0, label=f"master {name}")
        position_axis.plot(
            slave_time, slave[:, column] * 1e3, color=color, ls="--", lw=1.0, label=f"slave {name}"
        )
        force = trace.values("master/feedback_force")[:, column]
        force_axis.plot(trace.time("master/feedback_force"), force, color=color, lw=1.0, label=f"f{name}")
    gap_time, gap = master_slave_gap(trace)
    unit, factor = gap_unit(gap)
    gap_axis.plot(gap_time, gap * factor, color="k", lw=0.8, label="|master - slave|")
    position_axis.set(ylabel="position [mm]", title="Master, and the slave mapped into the master frame")
    gap_axis.set(ylabel=f"gap [{unit}]")
    force_axis.set(xlabel="time [s]", ylabel="feedback force [N]")
    if len(time) > 1:
        force_axis.set_xlim(time[0], time[-1])
    for axis in (position_axis, gap_axis, force_axis):
        _legend_outside(axis, fontsize=7)
        axis.grid(alpha=0.3)


def master_figures(trace: Trace) -> Figures:
    gap = master_slave_gap(trace)[1]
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
        (9, 7.5),
        draw_master,
        master_figures,
    ),
)


def panels_of(trace: Trace) -> list[Panel]:
    return [panel for panel in PANELS if all(entity in trace.channels for entity in panel.channels)]


def summary_of(trace: Trace) -> dict:
    summary: dict = {
        "trace": str(trace.path),
        "ticks": trace.ticks,
        "events": len(trace.events),
        "cut": trace.cut,
    }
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
