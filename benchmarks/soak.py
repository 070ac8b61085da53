"""A soak of the safety promise: randomized short sessions, run in parallel, checked for every
invariant of docs/safety.md. One JSON line on stdout; each violation on stderr.

    python benchmarks/soak.py [--sessions N] [--seed S] [--workers W] [--duration S]

    python benchmarks/soak.py --sessions 1000 --seed 1 --workers 2 --duration 2

(From a worktree beside an editable install of another, `PYTHONPATH=.` makes it run this tree's
code.)

Each session is a shipped one (the teleoperated slab press, the cooperative slab or membrane
press, skull path tracing, the sinus) with parameters drawn from the documented ranges (limit
1-30 mN, mapping scale 0.05-2, master loop 100-1000 Hz, physics 1-4 kHz, feedback gamma
100-2000) and a random schedule of faults: sensor dropouts and spikes (the sensor model's
probabilities), saturation (a tip sensor range 1.15-2.5 x the limit, the spikes beyond it),
bias steps (`tip_sensor_bias` windows), a stalled fixture updater (`fixtures.updater_stall`),
a watchdog timeout (a `slave_stall` longer than the master watchdog's cycles), a dead sensor,
non-finite commands, and contradictory hard constraints (two parallel planes whose bands do
not meet: the controller must relax or hold, with events, never raise).

Checked in every run: the true tissue force within 1.1 x the limit (outside a bias window
and 0.2 s after it: a bias the sensor cannot see is outside the promise, docs/safety.md, so
there the soak checks that it is reported), the measured tip speed within 1.05 x its bound,
every command finite, each injected fault reported as the episode it causes, the trace
readable by rerun's own reader (`unreadable_traces` otherwise) and agreeing with the summary
(peak force, tears, the onsets of every episode kind), no exception, and each session's peak
RSS under `--rss-bound-mb` (the high-water mark reset before each run). `worst_peak_over_limit`
is taken where the force invariant is. A configuration the admission refuses before the run
(the promise's other half) is counted in `refused`, not run.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import resource
import sys
import tempfile
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

from teleop.fault_schedule import MODE_KINDS
from teleop.trace import TraceReadError, read_events, read_trace

SESSIONS = Path(__file__).resolve().parents[1] / "configs" / "sessions"
RATES = (1000.0, 500.0, 250.0, 200.0, 125.0, 100.0)
PHYSICS = (1000.0, 2000.0, 3000.0, 4000.0)
SLAB = {"kind": "slab", "point": [0.0, 0.0, 0.1395], "normal": [0, 0, 1]}
MEMBRANE = {"kind": "membrane", "front": [0.002, 0.0, 0.139], "path": {"line": [1, 0, 0]}}
# The episode each injected fault must raise (its window long enough to be detected).
EXPECTED = {
    "tip_sensor_dead": ("tip_sensor_dead", 0.02),
    "handle_sensor_dead": ("handle_sensor_dead", 0.02),
    "slave_stall": ("slave_watchdog", 0.02),  # the slave's controller runs no cycle
    "non_finite_intent": ("non_finite_slave_command", 0.01),
    "non_finite_feedback": ("non_finite_master_command", 0.01),
    "tip_sensor_bias": ("tip_sensor_bias", 0.001),
}
BIAS_SETTLE = 0.2  # s after a bias window in which the true force is not held to the limit
# A session's peak RSS (MB), sessions of 2.5 s at most: the sinus (its mesh and distance field)
# peaks near 2.3 GB at 2 s, the others under 1 GB.
RSS_BOUND_MB = 3072.0
# Contradictory hard constraints: two planes 1 mm apart, each band 10 um wide: no tip meets both.
CONTRADICTION = [
    {"kind": "plane", "name": f"side_{i}", "point": [0.0, y, 0.0], "normal": [0, 1, 0], "tolerance": 1.0e-5}
    for i, y in enumerate((-0.0005, 0.0005))
]


def draw(rng: np.random.Generator, duration: float) -> tuple[str, dict]:
    """A shipped session's name and the changes that make this run of it."""
    name = str(
        rng.choice(
            [
                "surface_following",
                "membrane_peel",
                "membrane_peel",
                "skull_path_tracing",
                "sinus_forbidden_region",
            ]
        )
    )
    changes: dict = {"session.seed": int(rng.integers(0, 10_000))}
    teleop = name == "surface_following"
    f_max = None
    if name in ("surface_following", "membrane_peel"):
        f_max = float(rng.uniform(0.001, 0.03))
        changes |= {
            "session.master_loop_rate_hz": float(rng.choice(RATES)),
            "session.physics_rate_hz": float(rng.choice(PHYSICS)),
            "scaling.limit": {"f_max": f_max, "f_spring": f_max / 5},
            "sim.tip_sensor": sensor(rng, f_max),
        }
    if teleop:
        changes |= {
            "scaling.feedback.gamma": float(rng.uniform(100.0, 2000.0)),
            "mapping.scale": float(rng.uniform(0.05, 2.0)),
            "operator.script": [
                {"hold": 0.1},
                {"move_by": [0.0, 0.0, -0.02], "speed": 0.01},
                {"move_by": [0.01, 0.0, 0.0], "speed": 0.01},
            ],
        }
        if rng.random() < 0.3:  # the fixture's updater stalls: the fixture expires
            start = float(rng.uniform(0.2, duration - 0.4))
            changes["fixtures.updater_stall"] = [round(start, 3), round(start + rng.uniform(0.01, 0.3), 3)]
    elif name == "membrane_peel":
        tissue = SLAB if rng.random() < 0.5 else MEMBRANE
        direction = [0.0, 0.0, -0.01] if tissue is SLAB else [-0.01, 0.0, 0.004]
        changes |= {
            "sim.tissue": tissue,
            "operator.script": [
                {"hold": 0.1},
                {"move_by": direction, "speed": 0.005},
                {"move_by": [0.0, 0.005, 0.0], "speed": 0.005},
            ],
        }
    if name != "sinus_forbidden_region" and rng.random() < 0.15:
        shipped = yaml.safe_load((SESSIONS / f"{name}.yaml").read_text())["controller"]
        changes["controller.constraints"] = shipped.get("constraints", []) + CONTRADICTION
    faults = schedule(rng, MODE_KINDS["teleop" if teleop else "cooperative"], duration, f_max)
    if faults:
        changes["faults"] = faults
    return name, changes


def sensor(rng: np.random.Generator, f_max: float) -> dict:
    """The tip sensor: dropouts, spikes, and a range just above the limit now and then (it
    saturates on the spikes and on the force itself; the admission wants it above 1.1 f_max)."""
    small = rng.random() < 0.3
    return {
        "noise": 0.00025,
        "range": float(rng.uniform(1.15, 2.5) * f_max) if small else 0.05,
        "dropout_probability": float(rng.choice([0.0, 0.05, 0.2])),
        "spike_probability": float(rng.choice([0.0, 0.005, 0.02])),
        "spike_magnitude": float(rng.uniform(0.001, 0.01)),
    }


def schedule(rng: np.random.Generator, kinds: tuple[str, ...], duration: float, f_max: float | None) -> list:
    """0-2 fault windows ending before the run does; a bias step up to the limit (2 mN without
    one) on a random axis, of either sign."""
    faults = []
    for _ in range(int(rng.integers(0, 3))):
        start = float(rng.uniform(0.2, duration - 0.4))
        fault = {
            "kind": str(rng.choice(kinds)),
            "start": round(start, 3),
            "end": round(start + float(rng.uniform(0.005, 0.3)), 3),
        }
        if fault["kind"] == "tip_sensor_bias":
            bias = [0.0, 0.0, 0.0]
            bias[int(rng.integers(0, 3))] = float(rng.uniform(-1.0, 1.0) * (f_max or 0.002))
            fault["bias"] = bias
        faults.append(fault)
    return faults


def variant(folder: Path, name: str, changes: dict, index: int) -> Path:
    document = yaml.safe_load((SESSIONS / f"{name}.yaml").read_text())
    if "fixtures" in document:
        document["fixtures"]["file"] = str((SESSIONS / document["fixtures"]["file"]).resolve())
    for key, value in changes.items():
        node, *parts, last = [document, *key.split(".")]
        for part in parts:
            node = node.setdefault(part, {})
        node[last] = value
    path = folder / f"soak_{index}.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


def injected(changes: dict) -> int:
    """The faults a run's changes inject: scheduled windows, an updater stall, a contradiction."""
    return (
        len(changes.get("faults", []))
        + ("fixtures.updater_stall" in changes)
        + any(c["name"].startswith("side_") for c in changes.get("controller.constraints", []))
    )


def reset_peak_rss() -> None:
    """Restart the process's RSS high-water mark (Linux: `5` to /proc/self/clear_refs), so that
    `peak_rss_mb` is one session's; where it cannot be reset the mark stays the worker's."""
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")


def peak_rss_mb() -> float:
    """The process's RSS high-water mark (MB) since the last reset (VmHWM), else its lifetime's."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KB on Linux


def check(index: int, seed: int, duration: float, rss_bound_mb: float = RSS_BOUND_MB) -> dict:
    """One session; what it broke (an empty `violations` list: nothing), `unreadable` when
    rerun cannot read its trace, `rss_mb` the session's peak RSS (MB)."""
    from teleop.session import SessionConfigError, load_session, run_session

    rng = np.random.default_rng([seed, index])
    name, changes = draw(rng, duration)
    result = {"index": index, "session": name, "faults": injected(changes), "violations": []}
    with tempfile.TemporaryDirectory() as folder:
        try:
            config = load_session(variant(Path(folder), name, changes, index))
        except SessionConfigError as exc:  # refused before the run: the promise's other half
            result["refused"] = str(exc).split(": ", 1)[1]
            result["changes"] = changes
            return result
        try:
            reset_peak_rss()
            record: dict = {}
            summary = run_session(config, Path(folder) / "soak.rrd", duration=duration, record=record)
            ticks = round(duration * 1000)
            result["violations"] = invariants(config, summary, record, ticks, changes)
            result["violations"] += agreement(summary)
            if config.scaling.limit is not None:  # outside bias windows, as the invariant
                result["peak_over_limit"] = promised_peak(record, ticks, changes) / config.scaling.limit.f_max
        except TraceReadError as exc:  # rerun's reader cannot decode the trace
            result["unreadable"] = str(exc)
        except Exception as exc:  # the soak counts these: none is expected
            result["exception"] = "".join(traceback.format_exception_only(exc)).strip()
    result["rss_mb"] = round(peak_rss_mb(), 1)
    if result["rss_mb"] > rss_bound_mb:
        result["violations"].append(f"peak RSS {result['rss_mb']} MB > {rss_bound_mb:g} MB")
    result["changes"] = changes
    return result


def agreement(summary: dict) -> list[str]:
    """The summary against its trace, read back with rerun's own reader: the peak true tissue
    force, the tears, and the onsets of every episode kind (each onset's text starts with its
    kind, then ':' or ' (value)')."""
    found = []
    channels = read_trace(summary["trace"])
    texts = [text for _, text in read_events(summary["trace"])]
    peak = float(np.linalg.norm(channels["tissue/force"][1], axis=1).max())
    if abs(peak - summary["peak_tip_force_n"]) > 1e-12 * max(peak, 1e-12):
        found.append(f"trace peak {peak} != summary {summary['peak_tip_force_n']}")
    if summary["tears"] is not None:
        torn = sum(text.startswith("membrane torn") for text in texts)
        if torn != summary["tears"]:
            found.append(f"trace has {torn} tear events, the summary {summary['tears']} tears")
    for kind, count in summary["faults"].items():
        onsets = sum(text.startswith((f"{kind}:", f"{kind} (")) for text in texts)
        if onsets != count:
            found.append(f"trace has {onsets} {kind} onsets, the summary {count}")
    return found


def promised_peak(record: dict, ticks: int, changes: dict) -> float:
    """The peak true tissue force (N) where the promise holds: outside each bias window and
    `BIAS_SETTLE` after it (a bias the sensor cannot see is outside the promise)."""
    force = np.linalg.norm(record["tissue/force"][:ticks], axis=1)
    for fault in changes.get("faults", []):
        if fault["kind"] == "tip_sensor_bias":
            force[round(fault["start"] * 1000) : round((fault["end"] + BIAS_SETTLE) * 1000)] = 0.0
    return float(force.max())


def invariants(config, summary: dict, record: dict, ticks: int, changes: dict) -> list[str]:
    found = []
    limit = config.scaling.limit
    peak = promised_peak(record, ticks, changes)
    if limit is not None and peak > 1.1 * limit.f_max:
        found.append(f"true tissue force {peak:.4g} N > 1.1 x {limit.f_max:.4g}")
    speed = float(np.linalg.norm(np.diff(record["tip/position"][:ticks], axis=0), axis=1).max() / 0.001)
    if speed > 1.05 * config.sim.max_tip_speed:
        found.append(f"tip speed {speed:.4g} m/s > 1.05 x {config.sim.max_tip_speed}")
    for channel in ("tool/twist_command", "master/command_after_safety"):
        if channel in record and not np.all(np.isfinite(record[channel][:ticks])):
            found.append(f"non-finite {channel}")
    return found + reported(config, summary, changes)


def free(fault: dict, faults: list) -> float:
    """The longest stretch (s) of `fault`'s window that no other fault masks: a stall stops the
    slave's samples and cycles (nothing there detects a dead sensor; a bias is reported as
    injected, so nothing masks it); a dead tip
    sensor or a stall holds the slave, so a non-finite intent (up to 20 ms after) never reaches a
    command and is not what they report."""
    start, end = round(fault["start"] * 1000), round(fault["end"] * 1000)
    open_ = np.ones(end - start, dtype=bool)
    for other in faults:
        masks = other["kind"] == "slave_stall" and fault["kind"] not in ("slave_stall", "tip_sensor_bias")
        masks = masks or (fault["kind"].startswith("non_finite") and other["kind"] == "tip_sensor_dead")
        if masks:
            after = 20 if fault["kind"].startswith("non_finite") else 0
            a, b = round(other["start"] * 1000) - start, round(other["end"] * 1000) + after - start
            open_[max(a, 0) : max(b, 0)] = False
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate(([0], open_.view(np.int8), [0])))))[::2]
    return float(runs.max()) / 1000 if len(runs) else 0.0


def reported(config, summary: dict, changes: dict) -> list[str]:
    """Each injected fault's episode, where its window is long enough to be detected."""
    found, counts = [], summary["faults"]
    faults = changes.get("faults", [])
    master_s = config.master_every * 0.001  # s per master cycle
    for fault in faults:
        kind, shortest = EXPECTED[fault["kind"]]
        length = fault["end"] - fault["start"]
        if free(fault, faults) >= shortest and counts.get(kind, 0) == 0:
            found.append(f"injected {fault['kind']} raised no {kind}")
        # A stall past the master watchdog's cycles (no fresh sample): the watchdog times out.
        timeout = (config.teleop.safety.watchdog_cycles + 2) * master_s if config.teleop else None
        if (
            fault["kind"] == "slave_stall"
            and timeout
            and length >= timeout
            and counts.get("watchdog", 0) == 0
        ):
            found.append(f"a {length:.3f} s slave stall timed no watchdog out")
    stall = changes.get("fixtures.updater_stall")
    if (
        stall
        and stall[1] - stall[0] >= 0.04 + 2 * master_s + 0.001
        and counts.get("fixture_expired:slab", 0) == 0
    ):
        found.append(f"a {stall[1] - stall[0]:.3f} s updater stall expired no fixture")
    contradiction = injected(changes) > len(faults) + bool(stall)
    if contradiction and counts.get("controller_relaxed", 0) + counts.get("controller_held", 0) == 0:
        found.append("contradictory hard constraints neither relaxed nor held the controller")
    return found


def soak(sessions: int, seed: int, workers: int, duration: float, rss_bound_mb: float = RSS_BOUND_MB):
    """Run the soak; (its JSON line as a dict, every session's result)."""
    start = time.perf_counter()
    with ProcessPoolExecutor(workers) as pool:
        results = list(
            pool.map(
                check, range(sessions), [seed] * sessions, [duration] * sessions, [rss_bound_mb] * sessions
            )
        )
    peaks = [r["peak_over_limit"] for r in results if "peak_over_limit" in r]
    line = {
        "sessions": len(results),
        "faults_injected": sum(r["faults"] for r in results),
        "invariant_violations": sum(len(r["violations"]) for r in results),
        "uncaught_exceptions": sum("exception" in r for r in results),
        "unreadable_traces": sum("unreadable" in r for r in results),
        "refused": sum("refused" in r for r in results),
        "worst_peak_over_limit": round(max(peaks), 4) if peaks else None,
        "peak_rss_mb": max(r["rss_mb"] for r in results if "rss_mb" in r) if sessions else None,
        "rss_bound_mb": rss_bound_mb,
        "wall_s": round(time.perf_counter() - start, 1),
    }
    return line, results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sessions", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--duration", type=float, default=2.5, help="simulated seconds per session")
    parser.add_argument(
        "--rss-bound-mb", type=float, default=RSS_BOUND_MB, help="a session's peak RSS bound (MB)"
    )
    arguments = parser.parse_args()
    line, results = soak(
        arguments.sessions, arguments.seed, arguments.workers, arguments.duration, arguments.rss_bound_mb
    )
    for r in results:
        if r["violations"] or "exception" in r or "unreadable" in r:
            print(json.dumps(r), file=sys.stderr)
    print(json.dumps(line))


if __name__ == "__main__":
    main()
