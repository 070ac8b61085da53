"""Freehand mode: the operator's hand holds the instrument itself, with no robot and no
controller (the "free hand" arm of the seed's path-tracing results, slides 59-60; issue 14,
docs/freehand.md). The tool is a free body (sims/freehand_tool.py): the hand's force at the
grip, the grip's rotational impedance and the weight it carries, the tissue's force on the tip;
tremor and drift reach the tip through nothing but the hand's own impedance.

The operator's script is written in tip coordinates, as in cooperative mode: the hand means the
tip to be at its target, and holds the grip a fixed offset above it (the tip's offset from the
grip as the hand took the tool), so `operator/target` and `tip/position` compare as in the
other modes.

A tick, in this order:
  1. the injected faults of this tick are applied to the tip sensor;
  2. the operator's hand wrench from its target and the grip's state of the last tick (an
     event when the hand's force ceiling starts to bind);
  3. the tool steps: the hand's wrench and the grip's at the grip, the tissue's force on the
     tip, physics, the tip sensor;
  4. the supervisor reads the tip sensor (dead, saturated; nothing acts on it);
  5. every channel of the tick is written to the trace buffers (`channels.FREEHAND_FRAME`:
     no controller's or scaler's channels; `tip/force_filtered` is NaN, nothing filters).
"""

from __future__ import annotations

import math

from scaling.force_filter import FilterParams
from teleop.session.build import Session
from teleop.session.pipeline import Pipeline
from teleop.session.stopwatch import MASTER_LOOP, OPERATOR, PHYSICS, TRACE

_UNFILTERED = (math.nan, math.nan, math.nan)


class FreehandPipeline(Pipeline):
    def __init__(self, session: Session) -> None:
        tool = session.robot  # the free tool (sims/freehand_tool.py): what the slave side steps
        (gx, gy, gz), (tx, ty, tz) = tool.grip_xyz(), tool.tip_xyz()
        self.grip_to_tip = (tx - gx, ty - gy, tz - gz)  # m, world, as the hand took the tool
        super().__init__(session, tool.tip_point())  # the script in tip coordinates
        self.tool = tool
        self.misses = 0  # consecutive missing tip readings
        # As a robot mode's filter calls a sensor dead (scaling.filter's default max_misses).
        self.max_misses = FilterParams().max_misses

    def tick(self, k: int) -> None:
        tool, watch = self.tool, self.watch
        # The tip pose the trace records: before physics, as in the other modes.
        tip_xyz, tip_quaternion = tool.tip_xyz(), tool.tip_quaternion()
        self.inject(k)
        watch.skip()
        hand = self.hand(tip_xyz)
        self.hand_ceiling(k)
        watch.lap(OPERATOR)
        self.physics(hand)
        watch.lap(PHYSICS)
        self.read(k)
        watch.lap(MASTER_LOOP)
        self.record(k, tool.hand_wrench, tip_xyz, tip_quaternion)
        watch.lap(TRACE)

    def hand(self, tip_xyz: tuple[float, float, float]) -> tuple[float, ...]:
        """The operator's wrench at the grip, from the grip's state seen as the tip it means;
        the eye looks at the tip itself (which the grip's tilt moves off that point)."""
        (gx, gy, gz), (ox, oy, oz) = self.tool.grip_xyz(), self.grip_to_tip
        return self.operator.step((gx + ox, gy + oy, gz + oz), self.tool.grip_velocity(), tip_xyz)

    def read(self, k: int) -> None:
        """The tick's tip reading, to the supervisor (a missing one counted, as a filter would)."""
        fx, fy, fz = self.slave.tip_force_sensed
        force = math.sqrt(fx * fx + fy * fy + fz * fz)
        self.misses = 0 if math.isfinite(force) else self.misses + 1
        self.supervisor.read(k, self.misses, self.misses >= self.max_misses, self.slave.tip_sensor, force)

    def record(self, k: int, hand, tip_xyz, tip_quaternion) -> None:
        """The tick's row (in the order of `channels.frame_layout` on FREEHAND_FRAME)."""
        slave, operator = self.slave, self.operator
        self.record_tissue(k)
        exact = slave.tip_wrench
        self.write_row(
            (k % self.rows) * self.row_bytes,
            *hand,
            *slave.tip_force_sensed,
            self.saturated(),
            *_UNFILTERED,
            exact[0],
            exact[1],
            exact[2],
            *slave.tissue_force,
            *tip_xyz,
            *tip_quaternion,
            *operator.target_xyz,
            operator.plan.segment_value,
            *self.tissue_state,
            *self.contact_row,
            *self.anatomy_row(tip_xyz, tip_quaternion),
        )
