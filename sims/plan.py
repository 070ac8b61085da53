"""The operator's plan: where the tip should be now, r(t), from the placed script.

A `move` is planned state to state with ruckig in 3 axes (jerk-limited, per-axis speed;
intermediate waypoints would need ruckig's cloud API: docs/references.md, "Libraries"). A `path`
(trace_path, approach, peel) is planned in its arc length s with a one-axis ruckig, to the
path's length at the path speed times the speed-accuracy factor the operator gives each tick
(docs/operator.md, "Speed-accuracy"); r = the polyline's point at s. A peel's segment ends
when the *seen* tip has moved its distance along its direction, not when the plan does: the
plan then holds at its end while the correction pulls on. Timed segments (hold, push,
release, clutch) keep r and end after their duration. A `force` level (a force protocol's:
sims/force_protocol.py) sets r to the seen tip, since the hand holds a force, not a place, so
the segment after the protocol starts where the tool is; it ends after its dwell, or, with the
protocol's remaining levels, once the seen tip moved its `distance` (the protocol's travel)
from where the protocol's first level began, or the tissue failed (`failures`, the tears the
operator sets each tick of a level, rose since then).
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from sims.errors import SimError
from sims.hand import HandParams
from sims.script import Segment

Vec3 = tuple[float, float, float]
_RETUNE = 0.02  # the path's speed limit is re-set when the factor moved this much (ruckig replans)


class Plan:
    def __init__(self, segments: list[Segment], start: np.ndarray, params: HandParams, dt: float) -> None:
        if not segments:
            raise SimError("operator.script: expected at least one segment")
        self.segments, self.params, self.dt = segments, params, dt
        self.position: Vec3 = tuple(float(x) for x in start)
        self.velocity: Vec3 = (0.0, 0.0, 0.0)
        # ruckig plans a segment's trajectory once (`calculate`) and the plan samples it each
        # tick (`at_time`, the time summed a dt at a time): what `Ruckig.update` does, with the
        # update's bookkeeping (its input compared, its output passed back) off the tick.
        self._moves = Ruckig(3, dt)
        self._move_in, self._move_path = InputParameter(3), Trajectory(3)
        self._move_in.current_position = list(self.position)
        self._move_in.current_velocity = [0.0, 0.0, 0.0]
        self._move_in.current_acceleration = [0.0, 0.0, 0.0]
        self._arc = Ruckig(1, dt)
        self._arc_in, self._arc_path = InputParameter(1), Trajectory(1)
        self._time: float | None = None  # s along the segment's trajectory (None: not planned)
        self._arc_state = (0.0, 0.0, 0.0)  # the arc's last sample: s, its rate and acceleration
        self.index, self._ticks, self._start = 0, 0, 0
        self._force_from: Vec3 | None = None  # the seen tip where the force protocol began
        self._skip_levels = False  # the protocol ended early: its remaining levels are skipped
        self.failures = 0.0  # the tissues' failures (tears) the hand sees, set during a protocol
        self._failures_from = 0.0  # ... where the protocol began
        self.kind = segments[0].kind  # the current segment's
        self.finished = False
        # `operator/segment`: the current segment's index as a float (the number of segments once
        # the script is over), kept here so that the trace row reads one attribute a tick
        self.segment_value = 0.0
        self._begin()

    @property
    def segment(self) -> Segment:
        return self.segments[self.index]  # the last one once the script is over

    def _begin(self) -> None:
        self._start, self._time = self._ticks, None
        segment, params = self.segments[self.index], self.params
        self.kind = segment.kind
        if segment.kind != "force":
            self._force_from = None
        if segment.kind == "move":
            inp = self._move_in
            # from where the plan is (a path or a peel may have ended it elsewhere, or moving)
            inp.current_position, inp.current_velocity = list(self.position), list(self.velocity)
            inp.target_position = segment.target.tolist()
            inp.target_velocity = [0.0, 0.0, 0.0]
            inp.target_acceleration = [0.0, 0.0, 0.0]
            inp.max_velocity = [params.speed(segment.speed)] * 3
            inp.max_acceleration = [params.max_acceleration] * 3
            inp.max_jerk = [params.max_jerk] * 3
        elif segment.kind == "path":
            self._begin_path(segment)

    def _begin_path(self, segment: Segment) -> None:
        points = segment.points if len(segment.points) > 1 else np.vstack([segment.points] * 2)
        self._points = points.tolist()
        pieces = np.diff(points, axis=0)
        lengths = np.linalg.norm(pieces, axis=1)
        self._units = (pieces / np.where(lengths > 0, lengths, 1.0)[:, None]).tolist()
        self._cumulative = np.r_[0.0, np.cumsum(lengths)].tolist()
        self._piece = 0
        self._path_speed = self.params.speed(segment.speed)
        self._limit = self._path_speed
        self._peel_from: Vec3 | None = None
        inp = self._arc_in
        ux, uy, uz = self._units[0]
        vx, vy, vz = self.velocity  # a peel that ended early leaves the plan moving
        inp.current_position, inp.current_velocity = [0.0], [max(vx * ux + vy * uy + vz * uz, 0.0)]
        inp.current_acceleration = [0.0]
        inp.target_position, inp.target_velocity, inp.target_acceleration = (
            [self._cumulative[-1]],
            [0.0],
            [0.0],
        )
        inp.max_velocity = [self._limit]
        inp.max_acceleration = [self.params.max_acceleration]
        inp.max_jerk = [self.params.max_jerk]

    def advance(self, slow: float, seen: Vec3) -> None:
        """One tick of the plan: `slow` (0-1] the speed-accuracy factor for a path, `seen` the tip
        as the operator sees it now (m)."""
        if not self.finished and self._step(slow, seen):
            following = self.index + 1
            if self._skip_levels:
                self._skip_levels = False
                while following < len(self.segments) and self.segments[following].kind == "force":
                    following += 1
            if following < len(self.segments):
                self.index = following
                self.segment_value = float(self.index)
                self._begin()
            else:
                self.finished = True
                self.segment_value = float(len(self.segments))
                self.velocity = (0.0, 0.0, 0.0)
        self._ticks += 1

    def _step(self, slow: float, seen: Vec3) -> bool:
        """Move r one tick; True when the segment is over."""
        kind = self.kind
        if kind == "move":
            return self._step_move()
        if kind == "path":
            return self._step_path(self.segments[self.index], slow, seen)
        if kind == "force":
            return self._step_force(self.segments[self.index], seen)
        self.velocity = (0.0, 0.0, 0.0)
        return (self._ticks - self._start) * self.dt >= self.segments[self.index].duration

    def _step_force(self, segment: Segment, seen: Vec3) -> bool:
        """A force level: r at the seen tip; True after the dwell, or once the seen tip moved
        farther than the protocol's travel from where it began or the tissue failed (tore)
        since then (its other levels skipped)."""
        if self._force_from is None:
            self._force_from, self._failures_from = seen, self.failures
        self.position, self.velocity = seen, (0.0, 0.0, 0.0)
        (x0, y0, z0), (x, y, z) = self._force_from, seen
        moved = math.sqrt((x - x0) ** 2 + (y - y0) ** 2 + (z - z0) ** 2)
        if moved > segment.distance or self.failures > self._failures_from:
            self._skip_levels = True
            return True
        return (self._ticks - self._start) * self.dt >= segment.duration

    def _plan(self, ruckig: Ruckig, inp: InputParameter, path: Trajectory) -> None:
        """The trajectory from `inp` into `path`, its time back at 0."""
        result = ruckig.calculate(inp, path)
        if result not in (Result.Working, Result.Finished):
            raise SimError(f"operator.script: segment {self.index}: ruckig failed with {result}")
        self._time = 0.0

    def _step_move(self) -> bool:
        if self._time is None:  # planned at its first tick, from where _begin left the input
            self._plan(self._moves, self._move_in, self._move_path)
        self._time += self.dt
        position, velocity, acceleration = self._move_path.at_time(self._time)
        self.position, self.velocity = tuple(position), tuple(velocity)
        if self._time > self._move_path.duration:
            # the next move starts from this acceleration (ruckig's update passed it back)
            self._move_in.current_acceleration = acceleration
            return True
        return False

    def _step_path(self, segment: Segment, slow: float, seen: Vec3) -> bool:
        if self._peel_from is None:
            self._peel_from = seen
        limit = self._path_speed * slow
        if abs(limit - self._limit) > _RETUNE * self._path_speed:
            self._limit = limit
            self._arc_in.max_velocity = [limit]
            if self._time is not None:  # replanned from the last sample (ruckig's update would)
                (s,), (speed,), (acceleration,) = self._arc_state
                inp = self._arc_in
                inp.current_position, inp.current_velocity = [s], [speed]
                inp.current_acceleration = [acceleration]
                self._time = None
        if self._time is None:
            self._plan(self._arc, self._arc_in, self._arc_path)
        self._time += self.dt
        self._arc_state = state = self._arc_path.at_time(self._time)
        (s,), (speed,) = state[0], state[1]
        self.position, self.velocity = self._at(s, speed)
        if segment.direction is None:
            return self._time > self._arc_path.duration
        (x0, y0, z0), (x, y, z), (dx, dy, dz) = self._peel_from, seen, segment.direction.tolist()
        along = ((x - x0) * dx + (y - y0) * dy + (z - z0) * dz) / math.sqrt(dx * dx + dy * dy + dz * dz)
        return along >= segment.distance  # the seen pull, closed loop

    def _at(self, s: float, speed: float) -> tuple[Vec3, Vec3]:
        """The polyline's point at arc length s (m) and the velocity at `speed` (m/s) along it."""
        cumulative = self._cumulative
        if not cumulative[self._piece] <= s <= cumulative[self._piece + 1]:
            self._piece = min(max(bisect.bisect_right(cumulative, s) - 1, 0), len(cumulative) - 2)
        j = self._piece
        (px, py, pz), (ux, uy, uz) = self._points[j], self._units[j]
        t = s - cumulative[j]
        return (px + t * ux, py + t * uy, pz + t * uz), (speed * ux, speed * uy, speed * uz)
