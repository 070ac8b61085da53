"""Tip-force filtering: a Kalman filter per axis on [F, dF/dt], run in its converged form.

filterpy designs and validates the filter (17-31 us per predict+update: docs/references.md,
"Libraries"); the loop runs the steady-state form x = F x; x += K_ss (z - H x), a few float
operations per axis.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from filterpy.common import Q_continuous_white_noise
from filterpy.kalman import KalmanFilter

from core.checks import bounded, check_bounds
from scaling.errors import ScalingError


@dataclass(frozen=True)
class FilterParams:
    """rate_hz: sensor rate; measurement_noise: sensor noise, 1 sigma (N); process_noise:
    spectral density of d2F/dt2 (N^2/s^3), how fast the true force may bend: larger follows
    faster and smooths less (too small adds lag, and lag in force feedback adds energy). The
    default, 1 N^2/s^3 (a 2.5 ms time constant at 1 kHz), is the limiter's: at 0.01 (6.8 ms)
    the estimate fell behind contact onsets, and 11 of 40 randomized teleoperated sessions
    pressed the tissue past 1.1 x the limit (none at 1; docs/safety.md); the operator's
    feedback is smoothed by a filter of its own (`FEEDBACK_FILTER`).
    gate_sigma: a reading whose innovation exceeds this many innovation sigmas is rejected;
    max_misses: consecutive missing (NaN/None) readings that raise `sensor_fault`;
    max_rejections: consecutive rejected readings after which the filter accepts a real step
    (contact onset) and restarts from the reading."""

    rate_hz: float = bounded(1000.0, low=0.0, strict=True, unit="Hz")
    measurement_noise: float = bounded(0.00025, low=0.0, strict=True, unit="N")
    process_noise: float = bounded(1.0, low=0.0, strict=True, unit="N^2/s^3")
    gate_sigma: float = bounded(6.0, low=0.0, strict=True, unit="innovation SDs")
    max_misses: int = bounded(10, low=1, integer=True, unit="readings")
    max_rejections: int = bounded(5, low=1, integer=True, unit="readings")

    def __post_init__(self) -> None:
        check_bounds(self, "", error=ScalingError)


@dataclass(frozen=True)
class SteadyStateDesign:
    """The converged filter: transition F, steady gain K_ss = [k_force, k_rate], the
    innovation standard deviation sqrt(H P_prior H^T + R) and the estimate's standard deviation
    sqrt(P_post[0, 0]) (N), all per axis."""

    transition: np.ndarray
    gain: np.ndarray
    innovation_sigma: float
    iterations: int
    estimate_sigma: float = 0.0


def make_kalman_filter(params: FilterParams) -> KalmanFilter:
    """The filterpy filter for one axis: constant force-rate model, force measured."""
    dt = 1.0 / params.rate_hz
    kf = KalmanFilter(dim_x=2, dim_z=1)
    kf.F = np.array([[1.0, dt], [0.0, 1.0]])
    kf.H = np.array([[1.0, 0.0]])
    kf.R = np.array([[params.measurement_noise**2]])
    kf.Q = Q_continuous_white_noise(dim=2, dt=dt, spectral_density=params.process_noise)
    kf.P = np.diag([params.measurement_noise**2 * 1e4, (params.measurement_noise * params.rate_hz) ** 2])
    return kf


def design_force_filter(params: FilterParams, max_iterations: int = 200_000) -> SteadyStateDesign:
    """Iterate filterpy's covariance recursion (independent of the data) until it converges.
    A design that cannot converge within `max_iterations` is refused before iterating: when
    even half the steps `_steps_needed` estimates exceed it (the loop takes 0.79-0.98 of the
    estimate: 63 of 64 for the default design, 50,766 of 64,091 at process_noise 1e-12). Without
    that the loop ran its 200,000 filterpy steps first, 20 s on a slow machine."""
    kf = make_kalman_filter(params)
    needed = _steps_needed(kf)
    if needed / 2.0 > max_iterations:
        raise ScalingError(
            f"filter design: the covariance would need about {needed:.3g} steps to converge"
            f" (at most {max_iterations}): process_noise too small for the measurement noise"
        )
    previous = None
    for iteration in range(1, max_iterations + 1):
        kf.predict()
        kf.update(np.array([[0.0]]))
        if previous is not None and np.max(np.abs(kf.P - previous)) <= 1e-14 * np.max(np.abs(kf.P)):
            innovation = float(np.sqrt(kf.S[0, 0]))
            estimate = float(np.sqrt(kf.P[0, 0]))
            return SteadyStateDesign(kf.F.copy(), kf.K[:, 0].copy(), innovation, iteration, estimate)
        previous = kf.P.copy()
    raise ScalingError(f"filter design: covariance did not converge in {max_iterations} steps")


def _steps_needed(kf: KalmanFilter) -> float:
    """An estimate of the steps the covariance recursion takes to converge to 1e-14: near its
    fixed point (scipy's discrete algebraic Riccati solution) the error shrinks by rho^2 a step,
    rho the spectral radius of the closed loop (I - K H) F, so log(1e-14) / (2 log rho); inf
    when there is no stabilizing solution."""
    try:
        prior = scipy.linalg.solve_discrete_are(kf.F.T, kf.H.T, kf.Q, kf.R)
    except (np.linalg.LinAlgError, ValueError):
        return math.inf
    gain = prior @ kf.H.T / (kf.H @ prior @ kf.H.T + kf.R)
    rho = float(np.max(np.abs(np.linalg.eigvals((np.eye(2) - gain @ kf.H) @ kf.F))))
    if not rho < 1.0:
        return math.inf
    return 1.0 if rho == 0.0 else math.log(1e-14) / (2.0 * math.log(rho))


def noise_gain(design: SteadyStateDesign) -> float:
    """The ratio of the force estimate's SD to the SD of white measurement noise through the
    steady-state filter: the sum of its squared impulse response, sqrt(P[0, 0]) of
    P = A P A^T + K K^T with A = (I - K H) F (the closed loop x+ = A x + K z). It depends on the
    gains only, not on the noise the filter was designed for: a sensor noisier than the design
    is smoothed by the same factor."""
    gain = design.gain.reshape(2, 1)
    closed = (np.eye(2) - gain @ np.array([[1.0, 0.0]])) @ design.transition
    covariance = scipy.linalg.solve_discrete_lyapunov(closed, gain @ gain.T)
    return math.sqrt(float(covariance[0, 0]))


FEEDBACK_FILTER = FilterParams(process_noise=0.01)  # smooth: the force the operator feels
DIRECTION_SIGMAS = 3.0  # an estimate within this many of its SDs of zero has no direction


class TipForceFilter:
    """Three axes of the steady-state filter with an outlier gate and missing-reading handling.

    `step(reading)` predicts, then corrects with each axis whose innovation is within
    gate_sigma innovation sigmas; a rejected axis keeps its prediction and is counted in
    `outliers`. A reading that is None or has a NaN holds the prediction on all axes; after
    `max_misses` in a row `sensor_fault` is raised, and it clears on the next valid reading,
    from which the state restarts: extrapolating a rate over a whole outage would leave an
    estimate of a force that is not there. The first valid reading initialises the state
    (force = reading, rate = 0). `noise_floor` (N): DIRECTION_SIGMAS estimate SDs.

    `held` is what a force limit must add to the estimate: per axis, the largest reading in
    magnitude that the gate rejected within the last `max_rejections` + 1 readings (missing ones
    included), 0.0 where there is none. The gate cannot tell a spike from a real fast rise in
    one sample; a limit that ignored a rejected rise would be blind for `max_rejections`
    readings while the tip drives into the tissue, and a limit that takes a spike slows or
    backs off briefly, which is safe. A rejected reading only ever adds to the force's size: its
    sign never says which way is unloading (a spike against a rise once made the rise look like
    an unloading motion, docs/safety.md), so the limit takes directions from the estimate.
    """

    def __init__(
        self, params: FilterParams, design: SteadyStateDesign | None = None, guard: bool = True
    ) -> None:
        """`guard`: keep `held` (a limit's filter); without it, it stays at zero."""
        self.params = params
        self._guarding = guard
        self.design = design or design_force_filter(params)
        self._dt = 1.0 / params.rate_hz
        self._k_force, self._k_rate = (float(k) for k in self.design.gain)
        self._gate = params.gate_sigma * self.design.innovation_sigma
        self.noise_floor = DIRECTION_SIGMAS * self.design.estimate_sigma
        self.force = [0.0, 0.0, 0.0]
        self.rate = [0.0, 0.0, 0.0]
        self.held = [0.0, 0.0, 0.0]  # the largest rejected reading of the window, per axis
        self._rejections = [0, 0, 0]
        self._hold_left = [0, 0, 0]  # rejected readings in the window, per axis (0: none open)
        self._rejected: list[list[list[float]]] = [[], [], []]  # per axis: [age, reading] in it
        self._window = params.max_rejections + 1
        self.initialised = False
        self.outliers = 0
        self.step_restarts = 0
        self.consecutive_misses = 0
        self.sensor_fault = False

    def step(self, reading: np.ndarray | Sequence[float] | None) -> list[float]:
        """Filtered force (N, 3 floats; this filter's own list, read it before the next step)."""
        force, rate, dt = self.force, self.rate, self._dt
        if reading is None:
            values = None
        else:
            values = reading.tolist() if isinstance(reading, np.ndarray) else reading
            if math.isnan(values[0] + values[1] + values[2]):
                values = None
        guarding = self._guarding
        if values is None:
            for axis in range(3):
                force[axis] += dt * rate[axis]
                if guarding and self._hold_left[axis]:
                    self._hold(axis, None)
            self.consecutive_misses += 1
            if self.consecutive_misses >= self.params.max_misses:
                # A dead sensor: the estimate holds (no rate to extrapolate over the outage)
                # and restarts from the first reading back.
                self.sensor_fault = True
                self.initialised = False
                rate[:] = (0.0, 0.0, 0.0)
                self._hold_left[:] = (0, 0, 0)
                self.held[:] = (0.0, 0.0, 0.0)
                self._rejected = [[], [], []]
            return force
        self.consecutive_misses = 0
        self.sensor_fault = False
        if not self.initialised:
            force[:] = values
            rate[:] = (0.0, 0.0, 0.0)
            self._rejections[:] = (0, 0, 0)
            self.initialised = True
            return force
        gate, k_force, k_rate = self._gate, self._k_force, self._k_rate
        rejections, hold_left = self._rejections, self._hold_left
        for axis in range(3):
            predicted = force[axis] + dt * rate[axis]
            value = values[axis]
            innovation = value - predicted
            if abs(innovation) > gate:
                self._reject(axis, value, predicted)
                continue
            rejections[axis] = 0
            force[axis] = predicted + k_force * innovation
            rate[axis] += k_rate * innovation
            if guarding and hold_left[axis]:
                self._hold(axis, None)
        return force

    def _reject(self, axis: int, value: float, predicted: float) -> None:
        """A reading the gate rejected on `axis`: the prediction stands, or after
        `max_rejections` in a row the state restarts at the reading."""
        self.outliers += 1
        self._rejections[axis] += 1
        if self._rejections[axis] >= self.params.max_rejections:
            # That many in a row is the force itself moving, not a spike: restart there.
            self.force[axis], self.rate[axis] = value, 0.0
            self._rejections[axis] = 0
            self.step_restarts += 1
        else:
            self.force[axis] = predicted
        if self._guarding:
            self._hold(axis, value)

    def _hold(self, axis: int, rejected: float | None) -> None:
        """`held[axis]` after this reading; `rejected` the axis' reading if the gate rejected it.
        The window is the last `max_rejections` + 1 readings: each rejected reading stays in it
        for that many readings (itself included), and `held` is the largest in magnitude of those
        still in it, of either sign (0.0 when none is)."""
        entries = self._rejected[axis]
        for entry in entries:
            entry[0] += 1.0
        while entries and entries[0][0] >= self._window:
            entries.pop(0)
        if rejected is not None:
            entries.append([0.0, rejected])
        largest = 0.0
        for _, value in entries:
            if abs(value) > abs(largest):
                largest = value
        self.held[axis] = largest
        self._hold_left[axis] = len(entries)
