"""Force-sensor model on top of PyBullet's exact reading: noise, drift, quantization, dropouts,
spikes. Seeded: the same seed gives the same corruption, and the physics never sees it."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from core.checks import bounded, check_bounds
from sims.errors import SimError

TIP_RANGE = 0.025  # N: an FBG micro-force tool's range (docs/safety.md)
HANDLE_RANGE = 12.0  # N: an ATI Nano17's Fx/Fy range (docs/safety.md)


@dataclass(frozen=True)
class SensorParams:
    """noise: white noise, 1 sigma (N; tools in the field 0.15-0.5 mN, docs/references.md,
    "Tip force figures");
    bias_drift: random-walk bias, N per sqrt(s); quantization: resolution (N, 0 = none);
    dropout_probability: chance per reading of a missing sample (NaN);
    spike_probability, spike_magnitude: chance per reading of a spike of that size (N) on one
    random axis; range: full scale per axis (N): a reading beyond it is clipped there and flagged
    (`SensorModel.take_clipped`), as a calibrated F/T sensor's out-of-range bit (docs/safety.md: 25 mN for the
    tip's FBG tool, 12 N for the handle's Nano17)."""

    noise: float = bounded(0.00025, low=0.0, unit="N")
    bias_drift: float = bounded(0.0, low=0.0, unit="N/sqrt(s)")
    quantization: float = bounded(0.0, low=0.0, unit="N")
    dropout_probability: float = bounded(0.0, low=0.0, high=1.0)
    spike_probability: float = bounded(0.0, low=0.0, high=1.0)
    spike_magnitude: float = bounded(0.005, low=0.0, unit="N")
    range: float = bounded(TIP_RANGE, low=0.0, strict=True, unit="N")

    def __post_init__(self) -> None:
        # The order of the checks (and so of a message when several are wrong) predates `Bound`.
        order = ("noise", "bias_drift", "quantization", "spike_magnitude", "dropout_probability")
        check_bounds(self, "sensor", (*order, "spike_probability", "range"), error=SimError)


_BLOCK = 1024  # readings drawn per call to the generator
_DROPOUT = (math.nan, math.nan, math.nan)


class SensorModel:
    """Corrupts exact 3-axis force readings; one seeded generator per sensor.

    Every reading consumes 6 normal and 4 uniform numbers, whichever corruptions fire, so the
    stream (and every later reading) does not depend on them. They are drawn in blocks of
    1024 readings: one generator call instead of two per reading. `dead` (set by a fault
    schedule) makes every reading missing, `offset` (N, 3 floats, set by a fault schedule) is
    added to every reading as a bias step; `take_clipped` tells whether one was clipped since
    it last looked."""

    def __init__(self, params: SensorParams, seed: int, timestep: float) -> None:
        self.params = params
        self._rng = np.random.default_rng(seed)
        self._drift_step = params.bias_drift * math.sqrt(timestep)
        self.bias = np.zeros(3)
        self._bias = [0.0, 0.0, 0.0]
        self.dropouts = 0
        self.spikes = 0
        self.saturations = 0
        self.clipped = False  # a reading was clipped since `take_clipped` last looked
        self.dead = False
        self.offset = (0.0, 0.0, 0.0)
        self._range = params.range
        self._normals: list[list[float]] = []
        self._uniforms: list[list[float]] = []
        self._next = 0

    def _draw(self) -> None:
        self._normals = self._rng.standard_normal((_BLOCK, 6)).tolist()
        self._uniforms = self._rng.random((_BLOCK, 4)).tolist()
        self._next = 0

    def take_clipped(self) -> bool:
        """Whether a reading was clipped since the last call (a latched status, as an F/T
        sensor's out-of-range bit: a slower reader still sees it)."""
        clipped, self.clipped = self.clipped, False
        return clipped

    def read(self, exact: np.ndarray | Sequence[float]) -> tuple[float, float, float]:
        """One corrupted reading (N, 3 floats; NaN on all axes for a dropout) of the first
        three values of `exact`. Floats, as PyBullet gives them: the slave side calls this at
        every physics step and a 3-array costs more to build than the arithmetic."""
        params = self.params
        if self._next == len(self._normals):
            self._draw()
        nx, ny, nz, dx, dy, dz = self._normals[self._next]
        dropout, spike, spike_axis, spike_sign = self._uniforms[self._next]
        self._next += 1
        bias = self._bias
        if self._drift_step:
            step = self._drift_step
            bias[0] += step * dx
            bias[1] += step * dy
            bias[2] += step * dz
            self.bias = np.array(bias)
        ox, oy, oz = self.offset
        bx, by, bz = bias[0] + ox, bias[1] + oy, bias[2] + oz
        sigma = params.noise
        ex, ey, ez = exact[:3].tolist() if isinstance(exact, np.ndarray) else exact[:3]
        rx, ry, rz = ex + sigma * nx + bx, ey + sigma * ny + by, ez + sigma * nz + bz
        if spike < params.spike_probability:
            kick = params.spike_magnitude * (1.0 if spike_sign < 0.5 else -1.0)
            axis = int(spike_axis * 3)
            if axis == 0:
                rx += kick
            elif axis == 1:
                ry += kick
            else:
                rz += kick
            self.spikes += 1
        if params.quantization:
            q = params.quantization
            rx, ry, rz = round(rx / q) * q, round(ry / q) * q, round(rz / q) * q
        if dropout < params.dropout_probability or self.dead:
            self.dropouts += 1
            return _DROPOUT
        top = self._range
        if rx > top or rx < -top or ry > top or ry < -top or rz > top or rz < -top:
            self.clipped = True
            self.saturations += 1
            rx, ry, rz = min(max(rx, -top), top), min(max(ry, -top), top), min(max(rz, -top), top)
        return (rx, ry, rz)
