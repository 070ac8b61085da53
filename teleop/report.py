"""`teleop report`: read a trace back and plot what a force analysis looks at first."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt
import numpy as np

from teleop.trace import read_events, read_trace


def _tissue_force(channels: dict, path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(ticks, tissue force (N, 3)) of a trace. A session that failed in its set-up leaves a
    trace with no ticks but with its error event; a recording with neither is not ours."""
    if "tissue/force" in channels:
        return channels["tissue/force"]
    if not read_events(path):
        raise KeyError("no tissue/force channel and no events")
    return np.zeros(0, dtype=np.int64), np.zeros((0, 3))


def summarize(path: str | Path, limit: float | None = None) -> dict:
    channels = read_trace(path)
    ticks, tissue = _tissue_force(channels, path)
    force = np.linalg.norm(tissue, axis=1)
    summary = {
        "trace": str(path),
        "ticks": len(ticks),
        "peak_tissue_force_n": float(np.nanmax(force)) if len(force) else 0.0,
        "events": len(read_events(path)),
    }
    if "tissue/state" in channels:
        state = channels["tissue/state"][1]
        summary["peeled_length_m"] = float(np.nanmax(state[:, 0])) if len(state) else 0.0
        summary["tears"] = int(np.nanmax(state[:, 3])) if len(state) else 0
    summary["tip_force_limit_n"] = limit if limit is not None else trace_limit(channels)
    return summary


def trace_limit(channels: dict) -> float | None:
    if "scaling/force_limit" not in channels or not len(channels["scaling/force_limit"][1]):
        return None
    value = float(channels["scaling/force_limit"][1][0, 0])
    return None if np.isnan(value) else value


def write_report(
    path: str | Path, output: str | Path, limit: float | None = None, dt: float = 0.001
) -> list[Path]:
    """PNG plots next to `output` (a stem): tip force vs time with the limit, force vs peel
    displacement, and the path error (operator target vs tip)."""
    channels = read_trace(path)
    limit = limit if limit is not None else trace_limit(channels)
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    files = []
    ticks, tissue = _tissue_force(channels, path)
    time = ticks * dt
    sensed = channels.get("tip/force_sensed", (ticks, np.full_like(tissue, np.nan)))[1]
    filtered = channels.get("tip/force_filtered", (ticks, np.full_like(tissue, np.nan)))[1]

    figure, axis = plt.subplots(figsize=(9, 4.5))
    axis.plot(time, np.linalg.norm(sensed, axis=1) * 1e3, color="0.75", lw=0.6, label="sensed |F| (noisy)")
    axis.plot(time, np.linalg.norm(filtered, axis=1) * 1e3, color="tab:blue", lw=1.0, label="filtered |F|")
    axis.plot(time, np.linalg.norm(tissue, axis=1) * 1e3, color="tab:red", lw=1.2, label="true tissue |F|")
    if limit is not None:
        axis.axhline(limit * 1e3, color="k", ls="--", lw=1.0, label=f"limit {limit * 1e3:g} mN")
    for tick, text in read_events(path):
        axis.axvline(tick * dt, color="tab:orange", lw=0.8)
        axis.annotate(text, (tick * dt, axis.get_ylim()[1] * 0.95), fontsize=7, rotation=90, va="top")
    axis.set(xlabel="time [s]", ylabel="tip force [mN]", title=f"Tip force: {Path(path).stem}")
    axis.legend(loc="upper left", fontsize=8)
    axis.grid(alpha=0.3)
    files.append(output.with_name(output.name + "_tip_force.png"))
    figure.tight_layout()
    figure.savefig(files[-1], dpi=110)
    plt.close(figure)

    if "tissue/state" in channels:
        state = channels["tissue/state"][1]
        figure, axis = plt.subplots(figsize=(6, 4.5))
        axis.plot(state[:, 0] * 1e3, state[:, 2] * 1e3, color="tab:green")
        axis.set(
            xlabel="peel front displacement [mm]",
            ylabel="flap tension [mN]",
            title="Force vs peel displacement",
        )
        axis.grid(alpha=0.3)
        files.append(output.with_name(output.name + "_peel.png"))
        figure.tight_layout()
        figure.savefig(files[-1], dpi=110)
        plt.close(figure)

    if "operator/target" in channels and "tip/position" in channels:
        target = channels["operator/target"][1]
        tip = channels["tip/position"][1]
        figure, axis = plt.subplots(figsize=(9, 3.5))
        axis.plot(time, np.linalg.norm(target - tip, axis=1) * 1e3, color="tab:purple")
        axis.set(
            xlabel="time [s]", ylabel="|target - tip| [mm]", title="Path error (operator intent vs tool tip)"
        )
        axis.grid(alpha=0.3)
        files.append(output.with_name(output.name + "_path_error.png"))
        figure.tight_layout()
        figure.savefig(files[-1], dpi=110)
        plt.close(figure)
    return files
