"""The channels a session records: their entity paths, widths and series names."""

from __future__ import annotations

from collections.abc import Sequence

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
    ("operator/segment", 1),
)


# A freehand session's (no robot, no controller, no scaler): FRAME without the controller's and
# the scaler's channels. `tip/force_filtered` is kept, NaN throughout (nothing filters the tip
# reading: docs/freehand.md), so that the force plot keeps its columns.
FREEHAND_FRAME = tuple(
    entry for entry in FRAME if not entry[0].startswith(("controller/", "tool/", "scaling/"))
)


def frame_layout(
    tissues: Sequence[Tissue],
    boundaries: bool,
    phantom_contact: bool = False,
    base: tuple[tuple[str, int], ...] = FRAME,
    anatomy: bool = False,
) -> tuple[tuple[str, int], ...]:
    """`base` (FRAME, or FREEHAND_FRAME), then each tissue's own record in the session's order
    (its channel and width; no tissue, no record), then the clearance to the anatomy when the
    controller has boundaries that measure it, then the phantom's contact forces when it
    collides, then (with boundaries) their rows and build time per cycle, then the tool's
    clearance to the true anatomy (`anatomy`: a sinus phantom, teleop/session/anatomy.py)."""
    records = tuple((tissue.channel, len(tissue.labels)) for tissue in tissues)
    clearance = (("controller/clearance", 1),) if boundaries else ()
    contact = (("phantom/contact", 2),) if phantom_contact else ()
    rows = (("controller/boundary_rows", 1), ("controller/boundary_us", 1)) if boundaries else ()
    true = (("anatomy/clearance", 1),) if anatomy else ()
    return (*base, *records, *clearance, *contact, *rows, *true)


def series_names(tissues: Sequence[Tissue]) -> dict[str, list[str]]:
    return {**SERIES_NAMES, **{tissue.channel: list(tissue.labels) for tissue in tissues}}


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
    "controller/boundary_rows": ["anatomy boundary rows written in the last cycle"],
    "controller/boundary_us": ["their build time in the last cycle [us]"],
    "anatomy/clearance": ["tool (shaft, tip bead) to the true anatomy [m]; < 0 past the wall"],
    "phantom/contact": ["on the tip bead [N] (tip sensor)", "on shaft and handle [N] (handle sensor only)"],
    "task/path_distance": ["tip to path [m]"],
    "operator/segment": ["script segment (index; the number of segments once the script is over)"],
}
STATUS_CODE = {SolveStatus.OPTIMAL: 0.0, SolveStatus.RELAXED: 1.0, SolveStatus.HELD: 2.0}
