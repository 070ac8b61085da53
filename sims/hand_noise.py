"""The hand's involuntary motion: physiological tremor and low-frequency drift (docs/operator.md).

Both are displacements of the hand's intended point, per world axis, generated a block of ticks
at a time (numpy, with the filter state carried from block to block) and read one tick at a
time as floats, so the 1 kHz loop makes no arrays. Each block kernel has a readable reference
beside it (`tremor_reference`, `drift_reference`); tests/test_operator_noise.py checks that they
agree sample for sample.

- Tremor (seed slide 12, "limited precision, hand tremor"): white noise through a Butterworth
  band-pass of 8-12 Hz designed with scipy.signal (`TREMOR_ORDER`, second-order sections). Its
  gain makes the stationary RMS the asked amplitude exactly: for unit white noise the output
  variance is the filter's noise power, `(1 / pi) integral_0^pi |H(e^jw)|^2 dw` (Parseval),
  computed from the design (`noise_power`), not from a run.
- Drift: an Ornstein-Uhlenbeck process `dx = -x / tau dt + sigma sqrt(2 / tau) dW`, stationary
  SD sigma, discretized exactly: `x[k+1] = a x[k] + sigma sqrt(1 - a^2) w[k]`, `a = exp(-dt /
  tau)`, `w` unit normal; its autocorrelation is `sigma^2 exp(-|lag| / tau)` and its power lies
  below the corner `1 / (2 pi tau)` Hz.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

BLOCK = 4096  # ticks of noise drawn at a time (any size gives the same bits: the state is carried)
TREMOR_BAND_HZ = (8.0, 12.0)  # docs/operator.md, "Tremor"
TREMOR_ORDER = 6  # Butterworth order of the band-pass's low-pass prototype: 94 % of the power in band
_WARM_UP_S = 2.0  # the filter runs this long before the first sample: stationary from t = 0


def tremor_filter(dt: float) -> np.ndarray:
    """The tremor's band-pass (second-order sections) at the sample period `dt` (s)."""
    return signal.butter(TREMOR_ORDER, TREMOR_BAND_HZ, btype="bandpass", fs=1.0 / dt, output="sos")


def noise_power(sos: np.ndarray, points: int = 1 << 16) -> float:
    """The output variance of `sos` driven by unit-variance white noise: the mean of |H|^2 over
    [0, pi) (Parseval; the midpoint rule on a smooth periodic integrand)."""
    frequencies = (np.arange(points) + 0.5) * math.pi / points
    _, response = signal.sosfreqz(sos, worN=frequencies)
    return float(np.mean(np.abs(response) ** 2))


class Tremor:
    """Band-limited tremor (m, 3 axes), `rms` per axis; `next()` the displacement of one tick."""

    def __init__(self, rms: float, dt: float, rng: np.random.Generator) -> None:
        self.sos = tremor_filter(dt)
        self.gain = rms / math.sqrt(noise_power(self.sos))
        self.rng = rng
        self.state = np.zeros((self.sos.shape[0], 2, 3))
        self.off = rms == 0.0
        if not self.off:
            self._filter(round(_WARM_UP_S / dt))  # discarded: the start-up transient
        self._block: list[list[float]] = []
        self._index = 0

    def _filter(self, count: int) -> np.ndarray:
        """`count` ticks of tremor (m, (count, 3)), the filter state carried on."""
        noise = self.rng.standard_normal((count, 3))
        out, self.state = signal.sosfilt(self.sos, noise, axis=0, zi=self.state)
        return self.gain * out

    def next(self) -> list[float]:
        if self.off:
            return [0.0, 0.0, 0.0]
        if self._index == len(self._block):
            self._block, self._index = self._filter(BLOCK).tolist(), 0
        value = self._block[self._index]
        self._index += 1
        return value

    def block(self) -> np.ndarray:
        """The next BLOCK ticks of `next()` at once (m, (BLOCK, 3)); not to be mixed with it."""
        return np.zeros((BLOCK, 3)) if self.off else self._filter(BLOCK)


def tremor_reference(rms: float, dt: float, rng: np.random.Generator, count: int) -> np.ndarray:
    """`count` ticks of `Tremor` (m, (count, 3)) in one pass: the same draws (warm-up first),
    filtered at once with no state carried."""
    sos = tremor_filter(dt)
    warm_up = round(_WARM_UP_S / dt)
    noise = rng.standard_normal((warm_up + count, 3))
    return rms / math.sqrt(noise_power(sos)) * signal.sosfilt(sos, noise, axis=0)[warm_up:]


class Drift:
    """Ornstein-Uhlenbeck drift (m, 3 axes) of stationary SD `sigma` and time constant `tau` (s),
    started in its stationary distribution; `next()` the displacement of one tick."""

    def __init__(self, sigma: float, tau: float, dt: float, rng: np.random.Generator) -> None:
        self.a = math.exp(-dt / tau)
        self.b = sigma * math.sqrt(1.0 - self.a * self.a)
        self.rng = rng
        self.off = sigma == 0.0
        self.last = sigma * rng.standard_normal(3) if not self.off else np.zeros(3)
        self._block: list[list[float]] = [self.last.tolist()]
        self._index = 0

    def next(self) -> list[float]:
        if self.off:
            return [0.0, 0.0, 0.0]
        if self._index == len(self._block):
            self._block, self._index = self._recur().tolist(), 0
        value = self._block[self._index]
        self._index += 1
        return value

    def _recur(self) -> np.ndarray:
        """The BLOCK ticks after `last` (m, (BLOCK, 3)); `last` becomes the final one."""
        noise = self.rng.standard_normal((BLOCK, 3))
        # x[k] = a x[k-1] + b w[k]: a first-order recursion, run by lfilter with its state
        block, _ = signal.lfilter([self.b], [1.0, -self.a], noise, axis=0, zi=(self.a * self.last)[None, :])
        self.last = block[-1]
        return block

    def block(self) -> np.ndarray:
        """The next BLOCK ticks of `next()` at once (m, (BLOCK, 3)); not to be mixed with it.
        `last` is the block's first tick (the start state, then each recursion's final one)."""
        if self.off:
            return np.zeros((BLOCK, 3))
        first = self.last
        return np.vstack((first[None, :], self._recur()[:-1]))


def drift_reference(sigma: float, tau: float, dt: float, rng: np.random.Generator, count: int) -> np.ndarray:
    """`count` ticks of `Drift` (m, (count, 3)), the recursion written out sample by sample."""
    a = math.exp(-dt / tau)
    b = sigma * math.sqrt(1.0 - a * a)
    x = sigma * rng.standard_normal(3)
    out = np.empty((count, 3))
    out[0] = x
    index = 1
    while index < count:
        noise = rng.standard_normal((BLOCK, 3))  # the draws in the kernel's order
        for w in noise:
            if index == count:
                break
            x = a * x + b * w
            out[index] = x
            index += 1
    return out


class HandNoise:
    """What the operator adds to its hand's point each tick, a block at a time: the tremor plus
    the drift (m) and the tremor's rate (m/s, its step's difference over `dt`; 0 at the first
    tick), as 6 floats per tick. The numpy sums and differences are the very operations the
    per-tick form (`hand_noise_reference`) does on floats, so the values are bit for bit its."""

    def __init__(self, tremor: Tremor, drift: Drift, dt: float) -> None:
        self.tremor, self.drift, self.rate = tremor, drift, 1.0 / dt
        self._previous: np.ndarray | None = None  # the last tremor of the block before
        self._rows: list[list[float]] = []
        self._index = 0

    def next(self) -> list[float]:
        """(n_x, n_y, n_z, tremor rate x, y, z) of this tick."""
        if self._index == len(self._rows):
            self._rows, self._index = self._block().tolist(), 0
        row = self._rows[self._index]
        self._index += 1
        return row

    def _block(self) -> np.ndarray:
        tremor, drift = self.tremor.block(), self.drift.block()
        before = np.vstack((tremor[:1] if self._previous is None else self._previous, tremor[:-1]))
        self._previous = tremor[-1:]
        return np.hstack((tremor + drift, (tremor - before) * self.rate))


def hand_noise_reference(tremor: Tremor, drift: Drift, dt: float, count: int) -> np.ndarray:
    """`count` ticks of `HandNoise`, a tick at a time from `Tremor.next` and `Drift.next`."""
    rate, last, rows = 1.0 / dt, None, []
    for _ in range(count):
        (ax, ay, az), (dx, dy, dz) = tremor.next(), drift.next()
        lx, ly, lz = last or (ax, ay, az)
        last = (ax, ay, az)
        rows.append((ax + dx, ay + dy, az + dz, (ax - lx) * rate, (ay - ly) * rate, (az - lz) * rate))
    return np.array(rows).reshape(count, 6)
