"""Force-sensor model on top of PyBullet's exact reading, in the sensor's own (tool) frame.

A real instrument-integrated sensor measures in its own frame, and its figures differ by axis:
an FBG tool resolves 0.25 mN across the shaft and about 2 mN along it (docs/sensing.md). So
each reading is made in the tool frame and reported back in the world frame, as a system does
with its kinematics:

    f_tool = world_R_tool^T f_world                       (exact)
    r_i    = clip(quantize(f_tool,i + sigma_i n_i + b_i [+ spike]), +-range_i)   per tool axis i
    r_world = world_R_tool r                              (what the loop reads)

Axes x, y of the tool frame are `transverse` (across the shaft), z is `axial` (the shaft's
axis: sims/urdf.py runs the tool z axis along the shaft toward the tip). The bias b_i is a
random walk per axis (`bias_drift`, N/sqrt(s): Var b_i(t) = bias_drift^2 t), the model of an
FBG tool's temperature drift over a session. Dropouts and spikes are sensor-wide. Seeded: the
same seed gives the same corruption, and the physics never sees it. `sensor_reading_reference`
is the readable numpy form of `SensorModel.read`; tests/test_sims_sensing.py checks they agree.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from core.checks import bounded, check_bounds
from core.so3 import Rows
from sims.errors import SimError

IDENTITY_ROWS: Rows = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_AXES = ("noise", "bias_drift", "quantization", "range")


@dataclass(frozen=True)
class AxisParams:
    """One tool axis of a force sensor (SI; docs/sensing.md has every default and its source).

    noise: white noise, 1 sigma (N); bias_drift: random-walk bias, N per sqrt(s);
    quantization: resolution (N, 0 = none); range: full scale (N): a reading beyond it is
    clipped there and flagged, as a calibrated sensor's out-of-range bit."""

    noise: float = bounded(0.00025, low=0.0, unit="N")
    bias_drift: float = bounded(0.0, low=0.0, unit="N/sqrt(s)")
    quantization: float = bounded(0.0, low=0.0, unit="N")
    range: float = bounded(0.02, low=0.0, strict=True, unit="N")

    def __post_init__(self) -> None:
        check_bounds(self, "sensor", _AXES, error=SimError)

    @property
    def reading_sigma(self) -> float:
        """The SD of one reading about the true force (N): the noise and, for a resolution
        finer than about two noise SDs, the quantization's uniform error (q^2 / 12)."""
        return math.sqrt(self.noise**2 + self.quantization**2 / 12.0)


# The tip: an FBG force-sensing tool. Transverse 0.25 mN (Iordachita et al. 2009), axial 2 mN
# (3-DOF FBG tools, He et al. 2014), 20 mN range (docs/sensing.md).
TIP_TRANSVERSE = AxisParams(noise=0.00025, range=0.02)
TIP_AXIAL = AxisParams(noise=0.002, range=0.02)
# The handle: an ATI Nano17, calibration SI-12-0.12: resolution 1/320 N on every force axis,
# range 12 N on Fx, Fy and 17 N on Fz (docs/sensing.md).
NANO17_RESOLUTION = 1.0 / 320.0  # N
HANDLE_TRANSVERSE = AxisParams(noise=NANO17_RESOLUTION, range=12.0)
HANDLE_AXIAL = AxisParams(noise=NANO17_RESOLUTION, range=17.0)
TIP_RANGE = TIP_TRANSVERSE.range  # N
HANDLE_RANGE = HANDLE_TRANSVERSE.range  # N


@dataclass(frozen=True)
class SensorParams:
    """A 3-axis force sensor in the tool frame: `transverse` (tool x, y) and `axial` (tool z,
    the shaft) axes, and what is sensor-wide: dropout_probability, the chance per reading of a
    missing sample (NaN on every axis); spike_probability, spike_magnitude (N), the chance per
    reading of a spike of that size on one random tool axis. Defaults: the tip's FBG tool."""

    transverse: AxisParams = field(default=TIP_TRANSVERSE)
    axial: AxisParams = field(default=TIP_AXIAL)
    dropout_probability: float = bounded(0.0, low=0.0, high=1.0)
    spike_probability: float = bounded(0.0, low=0.0, high=1.0)
    spike_magnitude: float = bounded(0.005, low=0.0, unit="N")

    def __post_init__(self) -> None:
        for name in ("transverse", "axial"):
            if not isinstance(getattr(self, name), AxisParams):
                raise SimError(f"sensor.{name}: expected AxisParams, got {getattr(self, name)!r}")
        check_bounds(
            self, "sensor", ("spike_magnitude", "dropout_probability", "spike_probability"), error=SimError
        )

    @property
    def range(self) -> float:
        """The smallest full scale of the axes (N): the largest force seen along any direction."""
        return min(self.transverse.range, self.axial.range)

    @property
    def worst_reading_sigma(self) -> float:
        """The largest per-axis reading SD (N): what a force along the noisiest axis gets."""
        return max(self.transverse.reading_sigma, self.axial.reading_sigma)

    @staticmethod
    def isotropic(**axis: float) -> SensorParams:
        """Both axes alike (`AxisParams` keys), the sensor-wide keys at their defaults."""
        return SensorParams(AxisParams(**axis), AxisParams(**axis))


TIP_SENSOR = SensorParams()
HANDLE_SENSOR = SensorParams(HANDLE_TRANSVERSE, HANDLE_AXIAL)

_BLOCK = 1024  # readings drawn per call to the generator
_DROPOUT = (math.nan, math.nan, math.nan)


class SensorModel:
    """Corrupts exact 3-axis force readings in the tool frame; one seeded generator per sensor.

    Every reading consumes 6 normal and 4 uniform numbers, whichever corruptions fire, so the
    stream (and every later reading) does not depend on them. They are drawn in blocks of
    1024 readings: one generator call instead of two per reading. `dead` (set by a fault
    schedule) makes every reading missing, `offset` (N, 3 floats, world axes, set by a fault
    schedule) is added to every reading as a bias step (before the range: it is the sensor's);
    `bias` is the drifting bias (N, tool axes). `saturations` counts the readings clipped,
    `take_clipped` tells whether one was since it last looked."""

    def __init__(self, params: SensorParams, seed: int, timestep: float) -> None:
        self.params = params
        self._rng = np.random.default_rng(seed)
        root = math.sqrt(timestep)
        transverse, axial = params.transverse, params.axial
        self._drift = (transverse.bias_drift * root, transverse.bias_drift * root, axial.bias_drift * root)
        self._drifting = any(self._drift)
        self._sigma = (transverse.noise, transverse.noise, axial.noise)
        self._step = (transverse.quantization, transverse.quantization, axial.quantization)
        self._top = (transverse.range, transverse.range, axial.range)
        self._bias = [0.0, 0.0, 0.0]
        self.dropouts = 0
        self.spikes = 0
        self.saturations = 0
        self.clipped = False  # a reading was clipped since `take_clipped` last looked
        self.dead = False
        self.offset = (0.0, 0.0, 0.0)
        self._normals: list[list[float]] = []
        self._uniforms: list[list[float]] = []
        self._next = 0
        # Without spikes or dropouts the uniform numbers decide nothing: drawn, not read.
        self._events = params.spike_probability > 0.0 or params.dropout_probability > 0.0
        self._no_events = [[1.0, 1.0, 1.0, 1.0]] * _BLOCK

    @property
    def bias(self) -> np.ndarray:
        """The drifting bias (N, tool axes)."""
        return np.array(self._bias)

    def _draw(self) -> None:
        """The next block's draws, the normals scaled by each axis's noise SD and bias step
        (numpy's products are the floats' own: the same bits as multiplying in `read`)."""
        normals = self._rng.standard_normal((_BLOCK, 6))
        normals *= self._sigma + self._drift
        self._normals = normals.tolist()
        uniforms = self._rng.random((_BLOCK, 4))
        self._uniforms = uniforms.tolist() if self._events else self._no_events
        self._next = 0

    def take_clipped(self) -> bool:
        """Whether a reading was clipped since the last call (a latched status, as an F/T
        sensor's out-of-range bit: a slower reader still sees it)."""
        clipped, self.clipped = self.clipped, False
        return clipped

    def read(
        self, exact: np.ndarray | Sequence[float], world_R_tool: Rows = IDENTITY_ROWS
    ) -> tuple[float, float, float]:
        """One corrupted reading (N, 3 floats, world frame; NaN on all axes for a dropout) of
        the first three values of `exact` (N, world), made in the tool frame whose rotation's
        rows are `world_R_tool`. Floats, as PyBullet gives them: the slave side calls this at
        every physics step and a 3-array costs more to build than the arithmetic."""
        params = self.params
        if self._next == len(self._normals):
            self._draw()
        nx, ny, nz, dx, dy, dz = self._normals[self._next]
        dropout, spike, spike_axis, spike_sign = self._uniforms[self._next]
        self._next += 1
        bias = self._bias
        if self._drifting:  # the steps are the normals times the drift's SD per step
            bias[0] += dx
            bias[1] += dy
            bias[2] += dz
        (a, b, c), (d, e, f), (g, h, i) = world_R_tool
        ex, ey, ez = exact[:3].tolist() if isinstance(exact, np.ndarray) else exact[:3]
        ox, oy, oz = self.offset
        ex, ey, ez = ex + ox, ey + oy, ez + oz
        # R^T f: the exact force (and the injected bias) in the tool frame, then corrupted there
        # (n: the noise, its SD applied in `_draw`).
        rx = a * ex + d * ey + g * ez + nx + bias[0]
        ry = b * ex + e * ey + h * ez + ny + bias[1]
        rz = c * ex + f * ey + i * ez + nz + bias[2]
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
        qx, qy, qz = self._step
        if qx:
            rx, ry = round(rx / qx) * qx, round(ry / qy) * qy
        if qz:
            rz = round(rz / qz) * qz
        if dropout < params.dropout_probability or self.dead:
            self.dropouts += 1
            return _DROPOUT
        tx, ty, tz = self._top
        if rx > tx or rx < -tx or ry > ty or ry < -ty or rz > tz or rz < -tz:
            self.clipped = True
            self.saturations += 1
            rx, ry, rz = min(max(rx, -tx), tx), min(max(ry, -ty), ty), min(max(rz, -tz), tz)
        # R r: back to the world frame.
        return (a * rx + b * ry + c * rz, d * rx + e * ry + f * rz, g * rx + h * ry + i * rz)


def sensor_reading_reference(
    exact_world: np.ndarray,
    world_R_tool: np.ndarray,
    params: SensorParams,
    normals: np.ndarray,
    uniforms: np.ndarray,
    bias_tool: np.ndarray,
    offset_world: np.ndarray,
    timestep: float,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """The readable form of `SensorModel.read` for one reading: (reading (3,) N world, NaN for
    a dropout; the bias after it (3,) N tool; whether it was clipped). `normals` (6,) and
    `uniforms` (4,) are that reading's draws; `bias_tool` the bias before it; `timestep` (s)
    the physics step. A dead sensor is a dropout of probability 1."""
    axes = (params.transverse, params.transverse, params.axial)
    sigma = np.array([axis.noise for axis in axes])
    drift = np.array([axis.bias_drift for axis in axes]) * math.sqrt(timestep)
    step = np.array([axis.quantization for axis in axes])
    top = np.array([axis.range for axis in axes])
    bias = bias_tool + drift * normals[3:]
    tool = world_R_tool.T @ (exact_world + offset_world) + sigma * normals[:3] + bias
    if uniforms[1] < params.spike_probability:
        tool[int(uniforms[2] * 3)] += params.spike_magnitude * (1.0 if uniforms[3] < 0.5 else -1.0)
    tool = np.where(step > 0, np.round(tool / np.where(step > 0, step, 1.0)) * step, tool)
    if uniforms[0] < params.dropout_probability:
        return np.full(3, np.nan), bias, False
    clipped = bool(np.any(np.abs(tool) > top))
    return world_R_tool @ np.clip(tool, -top, top), bias, clipped
