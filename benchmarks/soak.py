"""A soak of the safety promise: randomized short sessions, run in parallel, checked for every
invariant of docs/safety.md. One JSON line on stdout; each violation on stderr.

    python benchmarks/soak.py [--sessions N] [--seed S] [--workers W] [--duration S]

Each session is a shipped one (the teleoperated slab press, the cooperative slab or membrane
press, skull path tracing, the sinus) with parameters drawn from the documented ranges (limit
1-30 mN, mapping scale 0.05-2, master loop 100-1000 Hz, physics 1-4 kHz, feedback gamma
100-2000, sensor dropouts and spikes) and a random schedule of injected faults. Checked in
every run: the true tissue force within 1.1 x the limit, the measured tip speed within 1.05 x
its bound, every command finite, each injected fault reported as the episode it causes, the
trace readable with the summary's peak in it, and no exception. A configuration the admission
refuses before the run (the promise's other half) is counted in `refused`, not run.
"""

from __future__ import annotations

import argparse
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
}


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
    if name in ("surface_following", "membrane_peel"):
        f_max = float(rng.uniform(0.001, 0.03))
        changes |= {
            "session.master_loop_rate_hz": float(rng.choice(RATES)),
            "session.physics_rate_hz": float(rng.choice(PHYSICS)),
            "scaling.limit": {"f_max": f_max, "f_spring": f_max / 5},
            "sim.tip_sensor": {
                "noise": 0.00025,
                "range": 0.05,
                "dropout_probability": float(rng.choice([0.0, 0.05, 0.2])),
                "spike_probability": float(rng.choice([0.0, 0.005, 0.02])),
                "spike_magnitude": float(rng.uniform(0.001, 0.01)),
            },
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
    kinds = list(MODE_KINDS["teleop" if teleop else "cooperative"])
    faults = []
    for _ in range(int(rng.integers(0, 3))):
        start = float(rng.uniform(0.2, duration - 0.4))  # ends before the run does
        faults.append(
            {
                "kind": str(rng.choice(kinds)),
                "start": round(start, 3),
                "end": round(start + float(rng.uniform(0.005, 0.3)), 3),
            }
        )
    if faults:
        changes["faults"] = faults
    return name, changes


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


def check(index: int, seed: int, duration: float) -> dict:
    """One session; what it broke (an empty `violations` list: nothing)."""
    from teleop.session import SessionConfigError, load_session, run_session
    from teleop.trace import read_trace

    rng = np.random.default_rng([seed, index])
    name, changes = draw(rng, duration)
    result = {"index": index, "session": name, "faults": len(changes.get("faults", [])), "violations": []}
    with tempfile.TemporaryDirectory() as folder:
        try:
            config = load_session(variant(Path(folder), name, changes, index))
        except SessionConfigError as exc:  # refused before the run: the promise's other half
            result["refused"] = str(exc).split(": ", 1)[1]
            result["changes"] = changes
            return result
        try:
            record: dict = {}
            summary = run_session(config, Path(folder) / "soak.rrd", duration=duration, record=record)
            ticks = round(duration * 1000)
            result["violations"] = invariants(config, summary, record, ticks, changes)
            channels = read_trace(summary["trace"])
            peak = float(np.linalg.norm(channels["tissue/force"][1], axis=1).max())
            if abs(peak - summary["peak_tip_force_n"]) > 1e-12 * max(peak, 1e-12):
                result["violations"].append(f"trace peak {peak} != summary {summary['peak_tip_force_n']}")
            if config.scaling.limit is not None:
                result["peak_over_limit"] = summary["peak_tip_force_n"] / config.scaling.limit.f_max
        except Exception as exc:  # the soak counts these: none is expected
            result["exception"] = "".join(traceback.format_exception_only(exc)).strip()
    result["changes"] = changes
    return result


def invariants(config, summary: dict, record: dict, ticks: int, changes: dict) -> list[str]:
    found = []
    limit = config.scaling.limit
    peak = float(np.linalg.norm(record["tissue/force"][:ticks], axis=1).max())
    if limit is not None and peak > 1.1 * limit.f_max:
        found.append(f"true tissue force {peak:.4g} N > 1.1 x {limit.f_max:.4g}")
    speed = float(np.linalg.norm(np.diff(record["tip/position"][:ticks], axis=0), axis=1).max() / 0.001)
    if speed > 1.05 * config.sim.max_tip_speed:
        found.append(f"tip speed {speed:.4g} m/s > 1.05 x {config.sim.max_tip_speed}")
    for channel in ("tool/twist_command", "master/command_after_safety"):
        if channel in record and not np.all(np.isfinite(record[channel][:ticks])):
            found.append(f"non-finite {channel}")
    faults = changes.get("faults", [])
    for fault in faults:
        kind, shortest = EXPECTED[fault["kind"]]
        # A dead tip sensor or a stall holds the slave first: a non-finite intent then never
        # reaches a command, and is not what they report.
        masked = fault["kind"].startswith("non_finite") and any(
            other["kind"] in ("tip_sensor_dead", "slave_stall")
            and other["start"] < fault["end"]
            and fault["start"] < other["end"] + 0.02
            for other in faults
        )
        if fault["end"] - fault["start"] >= shortest and not masked and summary["faults"].get(kind, 0) == 0:
            found.append(f"injected {fault['kind']} raised no {kind}")
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sessions", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--duration", type=float, default=2.5, help="simulated seconds per session")
    arguments = parser.parse_args()
    start = time.perf_counter()
    with ProcessPoolExecutor(arguments.workers) as pool:
        results = list(
            pool.map(
                check,
                range(arguments.sessions),
                [arguments.seed] * arguments.sessions,
                [arguments.duration] * arguments.sessions,
            )
        )
    violations = [r for r in results if r["violations"]]
    exceptions = [r for r in results if "exception" in r]
    for r in violations + exceptions:
        print(json.dumps(r), file=sys.stderr)
    peaks = [r["peak_over_limit"] for r in results if "peak_over_limit" in r]
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(
        json.dumps(
            {
                "sessions": len(results),
                "faults_injected": sum(r["faults"] for r in results),
                "invariant_violations": sum(len(r["violations"]) for r in results),
                "uncaught_exceptions": len(exceptions),
                "refused": sum("refused" in r for r in results),
                "worst_peak_over_limit": round(max(peaks), 4) if peaks else None,
                "peak_rss_mb": round(children, 1),
                "wall_s": round(time.perf_counter() - start, 1),
            }
        )
    )


if __name__ == "__main__":
    main()
