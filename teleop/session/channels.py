"""The channels a session records: their entity paths, widths and series names."""

from __future__ import annotations

from sims.tissue import Tissue
from teleop.controller import SolveStatus

# The channels every tick writes, in the order the pipelines build their row: one buffer, one
# row assignment per tick (`TraceRecorder.frame`).
FRAME = (
    ("hand/wrench", 6),
    ("tip/force_sensed", 3),
    ("tip/sensor_saturated", 1),
    ("tip/force_filtered", 3),
    ("tip/force_exact", 3),
    ("tissue/force", 3),
    ("tip/position", 3),
    ("tip/rotation_xyzw", 4),
    ("controller/status", 1),
    ("controller/max_slack", 1),
    ("tool/twist_command", 6),
    ("scaling/limit_factors", 3),
    ("controller/solve_us", 1),
    ("controller/active_rows", 1),
    ("operator/target", 3),
)


def frame_layout(tissue: Tissue | None, boundaries: bool) -> tuple[tuple[str, int], ...]:
    """FRAME, then the tissue's own record (its channel and width; no tissue, no record), then
    the clearance to the anatomy when the controller has boundaries that measure it."""
    tissue_record = () if tissue is None else ((tissue.channel, len(tissue.labels)),)
    clearance = (("controller/clearance", 1),) if boundaries else ()
    return (*FRAME, *tissue_record, *clearance)


def series_names(tissue: Tissue | None) -> dict[str, list[str]]:
    return SERIES_NAMES if tissue is None else {**SERIES_NAMES, tissue.channel: list(tissue.labels)}


# Teleoperation's every-tick channels, likewise in one buffer (`TeleopPipeline.record_master`).
TELEOP_FRAME = (
    ("master/position", 3),
    ("master/command_before_safety", 6),
    ("master/command_after_safety", 6),
    ("master/fixture_wrench", 6),
    ("master/feedback_force", 3),
    ("master/passivity_energy", 1),
    ("master/passivity_damping", 1),
    ("mapping/engaged", 1),
    ("mapping/state", 1),
    ("mapping/tracking_error", 2),
    ("master/rotation_xyzw", 4),
    ("slave/desired_position", 3),
    ("mapping/slave_in_master", 3),
)
SERIES_NAMES = {
    "hand/wrench": ["fx", "fy", "fz", "tx", "ty", "tz"],
    "tip/force_sensed": ["x", "y", "z"],
    "tip/sensor_saturated": ["1: a reading of this tick was clipped at the range"],
    "tip/force_filtered": ["x", "y", "z"],
    "tip/force_exact": ["x", "y", "z"],
    "tissue/force": ["x", "y", "z"],
    "mapping/tracking_error": ["position [m]", "orientation [rad]"],
    "mapping/state": ["0 clutched, 1 engaged, 2 held"],
    "master/passivity_energy": ["E [J]"],
    "master/passivity_damping": ["alpha [N s/m]"],
    "controller/clearance": ["shaft to anatomy [m]"],
    "task/path_distance": ["tip to path [m]"],
}
STATUS_CODE = {SolveStatus.OPTIMAL: 0.0, SolveStatus.RELAXED: 1.0, SolveStatus.HELD: 2.0}
