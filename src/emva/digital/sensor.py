"""Measurement chain: the laser position sensor and the velocity estimator.

The sensor (Appendix A: 0-10 mm, 37 kHz) is a first-order lag followed by
Gaussian noise, quantisation and clipping to the range, read once per
sample. The velocity is not measured: a discrete derivative filter, a
backward difference behind a Butterworth low-pass of configurable order and
cut-off, reconstructs it from the readings, with noise and delay. The
dead-zone width ``eps`` of eq. (18)-(19) is chosen from the filter's output
noise when it is not given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import signal

from ..errors import ParameterError

__all__ = ["EstimatorDelay", "SensorModel", "VelocityEstimator"]


@dataclass(frozen=True)
class SensorModel:
    """Laser position sensor read by the control task (SI units).

    ``bandwidth`` (Hz) of the first-order lag, ``math.inf`` for none;
    ``noise_std`` and ``quantum`` (m) of each reading, ``0`` for none; the
    reading is clipped to ``[0, range]`` and equals ``x + offset``;
    ``sample_period`` (s) of the control task; ``seed`` of the noise.
    """

    sample_period: float = 70e-6
    bandwidth: float = 37e3
    noise_std: float = 2.0e-6
    quantum: float = 10e-3 / 4096
    range: float = 10e-3
    offset: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sample_period) and self.sample_period > 0):
            raise ParameterError(
                f"sensor.sample_period = {self.sample_period:g} s: expected a finite number > 0")
        if not self.bandwidth > 0:
            raise ParameterError(
                f"sensor.bandwidth = {self.bandwidth:g} Hz: expected a number > 0 "
                f"(math.inf for an ideal sensor)")
        for name in ("noise_std", "quantum"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"sensor.{name} = {value:g} m: expected a finite number >= 0")
        if not (math.isfinite(self.range) and self.range > 0):
            raise ParameterError(f"sensor.range = {self.range:g} m: expected a number > 0")
        if self.seed < 0:
            raise ParameterError(f"sensor.seed = {self.seed}: expected an integer >= 0")

    @classmethod
    def from_params(cls, params) -> SensorModel:
        s = params.sensor
        bw = s["bandwidth"] if s["bandwidth"] > 0 else math.inf
        return cls(s["sample_period"], bw, s["noise_std"], s["quantum"], s["range"],
                   s["offset"], int(s["seed"]))

    @classmethod
    def ideal(cls, sample_period: float = 70e-6) -> SensorModel:
        """No lag, no noise, no quantisation, a range covering any stroke."""
        return cls(sample_period, math.inf, 0.0, 0.0, 1.0, 0.0, 0)

    @property
    def omega(self) -> float:
        """Lag corner in rad/s (0 stands for no lag in the kernel)."""
        return 0.0 if math.isinf(self.bandwidth) else 2 * math.pi * self.bandwidth

    @property
    def reading_std(self) -> float:
        """Standard deviation of a reading's error: noise and quantisation (q^2/12)."""
        return math.sqrt(self.noise_std ** 2 + self.quantum ** 2 / 12.0)

    def noise(self, n: int, stream: int = 0) -> np.ndarray:
        """``n`` standard normals of the noise, reproducible from (seed, stream)."""
        rng = np.random.default_rng([self.seed, stream])
        return rng.standard_normal(n) if self.noise_std > 0 else np.zeros(n)


@dataclass(frozen=True)
class EstimatorDelay:
    """Phase lag of the estimator against a true derivative at ``frequency``."""

    frequency: float  # Hz
    phase_deg: float  # lag, degrees
    delay: float  # equivalent time delay, s
    gain: float  # magnitude relative to the true derivative


@dataclass(frozen=True)
class VelocityEstimator:
    """``v_k = D(z) x_k``: backward difference behind a Butterworth low-pass.

    ``order = 0`` is the plain difference ``(x_k - x_{k-1}) / Ts``; otherwise
    a Butterworth low-pass of that order with ``cutoff`` (Hz), discretised by
    the bilinear transform at the sample rate, filters the difference.
    """

    sample_period: float = 70e-6
    order: int = 2
    cutoff: float = 1000.0

    def __post_init__(self) -> None:
        if self.order not in range(7):
            raise ParameterError(f"sensor.filter_order = {self.order!r}: expected 0 to 6")
        nyquist = 0.5 / self.sample_period
        if self.order > 0 and not 0 < self.cutoff < nyquist:
            raise ParameterError(
                f"sensor.filter_cutoff = {self.cutoff:g} Hz: expected a number in "
                f"(0, {nyquist:g}) Hz, below the Nyquist frequency")

    @classmethod
    def from_params(cls, params) -> VelocityEstimator:
        s = params.sensor
        return cls(s["sample_period"], int(s["filter_order"]), s["filter_cutoff"])

    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """``(b, a)`` of the whole filter, of equal length, ``a[0] = 1``."""
        b, a, _ = _design(self.sample_period, self.order, self.cutoff)
        return b.copy(), a.copy()

    def initial_state(self, x: float) -> np.ndarray:
        """Filter state of a reading held at ``x`` forever (estimate 0)."""
        return _design(self.sample_period, self.order, self.cutoff)[2] * x

    def response(self, frequency: float) -> complex:
        b, a = self.coefficients()
        _, h = signal.freqz(b, a, worN=[frequency], fs=1.0 / self.sample_period)
        return complex(h[0])

    def delay_at(self, frequency: float) -> EstimatorDelay:
        """Phase lag (and its time equivalent) against ``j w`` at ``frequency`` (Hz)."""
        w = 2 * math.pi * frequency
        ratio = self.response(frequency) / (1j * w)
        lag = -math.atan2(ratio.imag, ratio.real)
        return EstimatorDelay(frequency, math.degrees(lag), lag / w, abs(ratio))

    def noise_gain(self) -> float:
        """Output standard deviation per unit of white input noise: ``||h||_2``."""
        return _noise_gain(self.sample_period, self.order, self.cutoff)

    def velocity_noise(self, sensor: SensorModel) -> float:
        """Standard deviation of the estimate at rest (noise and quantisation)."""
        return sensor.reading_std * self.noise_gain()


@lru_cache(maxsize=64)
def _design(ts: float, order: int, cutoff: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients and the unit steady state of the estimator (cached: sweeps reuse them)."""
    diff = np.array([1.0, -1.0]) / ts
    if order == 0:
        b, a = diff, np.array([1.0])
    else:
        b_lp, a_lp = signal.butter(order, cutoff, fs=1.0 / ts)
        b, a = np.convolve(b_lp, diff), np.asarray(a_lp, dtype=float)
    n = max(b.size, a.size)
    b, a = np.pad(b, (0, n - b.size)), np.pad(a, (0, n - a.size))
    return b, a, signal.lfilter_zi(b, a)


@lru_cache(maxsize=64)
def _noise_gain(ts: float, order: int, cutoff: float) -> float:
    b, a, _ = _design(ts, order, cutoff)
    impulse = np.zeros(20000)
    impulse[0] = 1.0
    h = signal.lfilter(b, a, impulse)
    return float(np.sqrt(np.sum(h * h)))
