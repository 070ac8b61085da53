"""A human operator: a plan, a hand that looks at the tip and corrects what it sees, tremor,
drift and a force ceiling (docs/operator.md has the equations and every default's source).

Every tick, with r(t) the plan (sims/plan.py), p the handle and y the tip (the same frame):

  seen tip      y_s(t) = y(t - tau_v)                        (visual delay tau_v)
  seen error    e(t)   = r(t - tau_v) - y_s(t)               (the error of tau_v ago)
  correction    c(t + dt) = c(t) + dt sat(K e(t), v_c)       (gain K, norm at most v_c)
  hand point    h(t)   = r(t - tau_r) + c(t) + n_tremor(t) + n_drift(t)   (reaction delay tau_r)
  hand force    F      = k (h - p) + b (h_dot - p_dot) + F_push,
                         h_dot = r_dot(t - tau_r) + c_dot + tremor_dot (a step's difference; not the drift's)
                F     <- F min(1, F_max / |F|)               (the force ceiling, counted)

The correction is an integrator on the seen error: a constant disturbance (the tool held back,
the hand's own drift, the admittance's lag behind a moving plan) is driven out, which an open
loop (K = 0) leaves in. With a unit plant the loop is McRuer's crossover model, K e^(-s tau_v) /
s (docs/operator.md, "Closed loop"). While the ceiling binds, and while the hand is off the
handle, clutching or pushing, c does not integrate (no wind-up). The speed-accuracy rule slows
a path's progress by 1 / (1 + |e| / accuracy) (Fitts-like; `speed_accuracy: false` switches it off).

A force protocol's level (`force` segments, sims/force_protocol.py) is the hand holding a
force: the wrench is force_gain x the level's tip force F, and nothing else (no spring, no
tremor, no drift), with force_gain the cooperative session's uForce gamma, so that the
admittance's rest is the tip force F (docs/study_tissue_characterization.md: the protocol stands
for the experiment's controlled constant force, which no hand holds to a tenth of a mN).

The pipelines call `step(handle_position, handle_velocity, tip_position)` every tick (floats or
arrays); without `tip_position` the hand looks at the handle itself.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable

import numpy as np

from sims.hand import PUSH_N, REACH_M, SEGMENT_S, SPEED_M_S, HandParams
from sims.hand_noise import Drift, HandNoise, Tremor
from sims.plan import Plan
from sims.script import (
    MOVES,
    PATHS,
    SEGMENTS,
    Script,
    ScriptStep,
    Segment,
    parse_script,
    read_script,
    script_schema,
)

Vec3 = tuple[float, float, float]
_NO_WRENCH = (0.0,) * 6
_NOISE_STREAM = 0x4F50  # the operator's random stream, apart from the session's others


def _floats(value: np.ndarray | Vec3) -> Vec3:
    return value.tolist() if isinstance(value, np.ndarray) else value


class ScriptedOperator:
    def __init__(
        self,
        script: list[Segment],
        start: np.ndarray,
        params: HandParams,
        seed: int,
        dt: float = 0.001,
        force_gain: float = 0.0,
        failures: Callable[[], float] | None = None,
    ) -> None:
        """`force_gain`: the handle force per unit tip force a force protocol's level holds (the
        cooperative session's gamma; 0: none); `failures`: the tissues' failure count (tears)
        now, which the hand sees during a protocol (None: it sees none)."""
        self.params, self.dt, self.force_gain = params, dt, force_gain
        self._failures = failures
        self.plan = Plan(script, start, params, dt)
        rng = np.random.default_rng([_NOISE_STREAM, seed])
        tremor = Tremor(params.tremor_amplitude, dt, np.random.default_rng(rng.integers(2**63)))
        drift = Drift(
            params.drift_sigma, params.drift_time_constant, dt, np.random.default_rng(rng.integers(2**63))
        )
        self._noise = HandNoise(tremor, drift, dt)  # tremor + drift and the tremor's rate, a tick
        here = self.plan.position
        self.visual_ticks = round(params.visual_delay / dt)
        # (plan, tip) pairs: the seen one is the oldest, visual_ticks old
        self._view: deque[tuple[Vec3, Vec3]] = deque(
            [(here, here)] * (self.visual_ticks + 1), maxlen=self.visual_ticks + 1
        )
        reaction = round(params.reaction_delay / dt)
        self._reaction: deque[tuple[Vec3, Vec3]] = deque(
            [(here, (0.0, 0.0, 0.0))] * (reaction + 1), maxlen=reaction + 1
        )
        self.correction: list[float] = [0.0, 0.0, 0.0]  # c (m)
        self.correction_rate: Vec3 = (0.0, 0.0, 0.0)  # c_dot (m/s)
        self.seen_tip: Vec3 = here
        self.seen_error = 0.0  # |e| (m)
        self.slow = 1.0  # the speed-accuracy factor of this tick
        self.ceiling_ticks = 0  # ticks the force ceiling bound
        self.ceiling_episodes = 0  # runs of such ticks
        self.ceiling_bound = False
        self._target: Vec3 = here
        self.clutch = False
        self.holding = True

    @property
    def finished(self) -> bool:
        return self.plan.finished

    @property
    def segment(self) -> Segment:
        return self.plan.segment

    @property
    def target(self) -> np.ndarray:
        """The hand's intended point now (m), before tremor and drift: r(t - tau_r) + c."""
        return np.array(self._target)

    @property
    def target_xyz(self) -> Vec3:
        """`target` as 3 floats."""
        return self._target

    def step(
        self,
        handle_position: np.ndarray | Vec3,
        handle_velocity: np.ndarray | Vec3,
        tip_position: np.ndarray | Vec3 | None = None,
    ) -> tuple[float, ...]:
        """The hand's wrench on the handle this tick (6 floats, N and N m, the handle's frame),
        from the handle's position (m) and velocity (m/s) and the tip's position (m) the eye
        looks at (None: the handle's)."""
        handle = _floats(handle_position)
        self._look(handle if tip_position is None else _floats(tip_position))
        plan = self.plan
        if plan.kind == "force" and self._failures is not None:
            plan.failures = self._failures()  # a tear ends the protocol (sims/plan.py)
        plan.advance(self.slow, self.seen_tip)
        kind = plan.kind
        self.clutch = kind == "clutch"
        self.holding = kind != "release"
        self._reaction.append((plan.position, plan.velocity))
        (rx, ry, rz), (ux, uy, uz) = self._reaction[0]
        (cx, cy, cz), (wx, wy, wz) = self.correction, self.correction_rate
        self._target = (rx + cx, ry + cy, rz + cz)
        # n = tremor + drift; s, the tremor's rate: the tremor moves the hand's point as a whole,
        # its rate enters the damper as the plan's. Not the drift's: an Ornstein-Uhlenbeck path
        # has white increments (22 mm/s of rate per 1 ms step at the defaults), which no hand's
        # slow wander has.
        nx, ny, nz, sx, sy, sz = self._noise.next()
        if not self.holding:
            self.ceiling_bound = False
            return _NO_WRENCH
        if kind == "force":
            if plan.finished:  # the protocol's plan is over: the hand holds no force (and no place)
                self.ceiling_bound = False
                return _NO_WRENCH
            gain = self.force_gain
            gx, gy, gz = plan.segment.force_xyz
            return self._ceiling(gain * gx, gain * gy, gain * gz)
        k, b = self.params.stiffness, self.params.damping
        (px, py, pz), (vx, vy, vz) = handle, _floats(handle_velocity)
        fx = k * (rx + cx + nx - px) + b * (ux + wx + sx - vx)
        fy = k * (ry + cy + ny - py) + b * (uy + wy + sy - vy)
        fz = k * (rz + cz + nz - pz) + b * (uz + wz + sz - vz)
        if kind == "push":
            gx, gy, gz = plan.segment.force_xyz
            fx, fy, fz = fx + gx, fy + gy, fz + gz
        return self._ceiling(fx, fy, fz)

    def _look(self, tip: Vec3) -> None:
        """What the eye sees this tick (the plan and the tip of tau_v ago), the correction it
        makes and the speed-accuracy factor."""
        self._view.append((self.plan.position, tip))
        (rx, ry, rz), seen = self._view[0]
        sx, sy, sz = seen
        ex, ey, ez = rx - sx, ry - sy, rz - sz
        error = math.sqrt(ex * ex + ey * ey + ez * ez)
        params = self.params
        if not math.isfinite(error):  # nothing seen (a non-finite tip): no correction, no slowing
            self.correction_rate, self.slow = (0.0, 0.0, 0.0), 1.0
            return
        self.seen_tip, self.seen_error = seen, error
        self.slow = 1.0 / (1.0 + error / params.accuracy) if params.speed_accuracy else 1.0
        kind = self.plan.kind
        # No wind-up: the hand is held (its ceiling), off, clutching, or pushing on purpose (the
        # push moves the tool off the plan; correcting it would erode the scripted force).
        no_correction = ("release", "clutch", "push", "force")  # a force level holds no place
        if self.ceiling_bound or kind in no_correction or params.correction_gain == 0.0:
            self.correction_rate = (0.0, 0.0, 0.0)
            return
        gain, rate = params.correction_gain, params.correction_gain * error
        if rate > params.correction_speed:
            gain *= params.correction_speed / rate
        self.correction_rate = (gain * ex, gain * ey, gain * ez)
        c, dt = self.correction, self.dt
        c[0] += dt * gain * ex
        c[1] += dt * gain * ey
        c[2] += dt * gain * ez

    def _ceiling(self, fx: float, fy: float, fz: float) -> tuple[float, ...]:
        """The force within the hand's ceiling (norm, direction kept), counted when it binds."""
        ceiling = self.params.force_ceiling
        size = math.sqrt(fx * fx + fy * fy + fz * fz)
        bound = size > ceiling
        if bound:
            self.ceiling_ticks += 1
            self.ceiling_episodes += not self.ceiling_bound
            scale = ceiling / size
            fx, fy, fz = fx * scale, fy * scale, fz * scale
        self.ceiling_bound = bound
        return (fx, fy, fz, 0.0, 0.0, 0.0)


__all__ = [
    "MOVES",
    "PATHS",
    "PUSH_N",
    "REACH_M",
    "SEGMENTS",
    "SEGMENT_S",
    "SPEED_M_S",
    "HandParams",
    "Script",
    "ScriptStep",
    "ScriptedOperator",
    "Segment",
    "parse_script",
    "read_script",
    "script_schema",
]
