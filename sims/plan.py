"""The operator's plan: where the tip should be now, r(t), from the placed script.

A `move` is planned state to state with ruckig in 3 axes (jerk-limited, per-axis speed;
intermediate waypoints would need ruckig's cloud API: docs/references.md, "Libraries"). A `path`
(trace_path, approach, peel) is planned in its arc length s with a one-axis ruckig, to the
path's length at the path speed times the speed-accuracy factor the operator gives each tick
(docs/operator.md, "Speed-accuracy"); r = the polyline's point at s. A peel's segment ends
when the *seen* tip has moved its distance along its direction, not when the plan does: the
plan then holds at its end while the correction pulls on. Timed segments (hold, push,
release, clutch) keep r and end after their duration.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from ruckig import InputParameter, OutputParameter, Result, Ruckig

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
        self._moves = Ruckig(3, dt)
        self._move_in, self._move_out = InputParameter(3), OutputParameter(3)
        self._move_in.current_position = list(self.position)
        self._move_in.current_velocity = [0.0, 0.0, 0.0]
        self._move_in.current_acceleration = [0.0, 0.0, 0.0]
        self._arc = Ruckig(1, dt)
        self._arc_in, self._arc_out = InputParameter(1), OutputParameter(1)
        self.index, self._ticks, self._start = 0, 0, 0
        self.finished = False
        # `operator/segment`: the current segment's index as a float (the number of segments once
        # the script is over), kept here so that the trace row reads one attribute a tick
        self.segment_value = 0.0
        self._begin()

    @property
    def segment(self) -> Segment:
        return self.segments[min(self.index, len(self.segments) - 1)]

    def _begin(self) -> None:
        self._start = self._ticks
        segment, params = self.segments[self.index], self.params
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
            if self.index + 1 < len(self.segments):
                self.index += 1
                self.segment_value = float(self.index)
                self._begin()
            else:
                self.finished = True
                self.segment_value = float(len(self.segments))
                self.velocity = (0.0, 0.0, 0.0)
        self._ticks += 1

    def _step(self, slow: float, seen: Vec3) -> bool:
        """Move r one tick; True when the segment is over."""
        segment = self.segments[self.index]
        if segment.kind == "move":
            result = self._moves.update(self._move_in, self._move_out)
            if result not in (Result.Working, Result.Finished):
                raise SimError(f"operator.script: segment {self.index}: ruckig failed with {result}")
            self.position = tuple(self._move_out.new_position)
            self.velocity = tuple(self._move_out.new_velocity)
            self._move_out.pass_to_input(self._move_in)
            return result == Result.Finished
        if segment.kind == "path":
            return self._step_path(segment, slow, seen)
        self.velocity = (0.0, 0.0, 0.0)
        return (self._ticks - self._start) * self.dt >= segment.duration

    def _step_path(self, segment: Segment, slow: float, seen: Vec3) -> bool:
        if self._peel_from is None:
            self._peel_from = seen
        limit = self._path_speed * slow
        if abs(limit - self._limit) > _RETUNE * self._path_speed:
            self._limit = limit
            self._arc_in.max_velocity = [limit]
        result = self._arc.update(self._arc_in, self._arc_out)
        if result not in (Result.Working, Result.Finished):
            raise SimError(f"operator.script: segment {self.index}: ruckig failed with {result}")
        (s,), (speed,) = self._arc_out.new_position, self._arc_out.new_velocity
        self._arc_out.pass_to_input(self._arc_in)
        self.position, self.velocity = self._at(s, speed)
        if segment.direction is None:
            return result == Result.Finished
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
