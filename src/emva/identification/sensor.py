"""A laser position sensor and synthetic bench records (:func:`synth_free`,
:func:`synth_onset`).

The sensor samples the exact simulated position at ``rate``, adds Gaussian
white noise of standard deviation ``noise_std``, rounds to ``resolution``
and clips to its measuring range (0-10 mm, as the paper's laser sensor).
Its 37 kHz bandwidth is not modelled: at 50 kHz sampling it delays the
signal by about 4 µs, below one sample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..control import OPEN_LOOP, KeyOnLaw
from ..errors import EmvaInputError
from ..params import Params
from ..simulate import simulate
from .data import FreeRecord, OnsetRecord, OnsetRun

__all__ = ["LaserSensor", "synth_free", "synth_onset", "default_gains"]


@dataclass(frozen=True)
class LaserSensor:
    """Sampling, Gaussian noise, quantisation and range of a laser sensor (SI units)."""

    rate: float = 50_000.0
    noise_std: float = 5e-6
    resolution: float = 1e-7
    range: tuple[float, float] = (0.0, 10e-3)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise EmvaInputError(f"sensor rate = {self.rate!r} Hz: expected a number > 0")
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise EmvaInputError(f"sensor noise std = {self.noise_std!r} m: expected a "
                                 f"number >= 0")
        if not (math.isfinite(self.resolution) and self.resolution >= 0):
            raise EmvaInputError(f"sensor resolution = {self.resolution!r} m: expected a "
                                 f"number >= 0")

    def times(self, t_start: float, t_end: float) -> np.ndarray:
        """Sample instants ``j / rate`` in ``[t_start, t_end]`` (0 is one of them)."""
        first = math.ceil(t_start * self.rate - 1e-9)
        last = math.floor(t_end * self.rate + 1e-9)
        return np.arange(first, last + 1) / self.rate

    def measure(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        y = np.asarray(x, dtype=float)
        if self.noise_std > 0:
            y = y + rng.normal(0.0, self.noise_std, y.shape)
        if self.resolution > 0:
            y = np.round(y / self.resolution) * self.resolution
        return np.clip(y, *self.range)


def _check_duration(t_end: float, sensor: LaserSensor) -> None:
    if not (math.isfinite(t_end) and t_end > 0):
        raise EmvaInputError(f"t_end = {t_end!r} s: expected a duration > 0")
    if t_end * sensor.rate < 2:  # a record needs two samples after release
        raise EmvaInputError(f"t_end = {t_end!r} s at the sensor rate {sensor.rate:g} Hz gives "
                             f"fewer than 2 samples; expected t_end >= {2 / sensor.rate:g} s")


def synth_free(params: Params, *, sensor: LaserSensor | None = None, t_end: float = 0.05,
               t_pre: float = 2e-3, seed: int | None = 0) -> FreeRecord:
    """Free response released at rest from the closed stop at ``t = 0``, as
    the sensor sees it, after ``t_pre`` seconds of the valve held closed."""
    sensor = sensor or LaserSensor()
    _check_duration(t_end, sensor)
    t = sensor.times(-t_pre, t_end)
    pre = t < 0
    x_rel = params["plant.x_min"]
    traj = simulate(params, OPEN_LOOP, x_init=x_rel, t_end=float(t[-1]), t_eval=t[~pre])
    x = np.concatenate([np.full(int(pre.sum()), x_rel), traj.x])
    x = sensor.measure(x, np.random.default_rng(seed))
    return FreeRecord(t, x, source=f"synth({params.source})")


def default_gains(params: Params) -> np.ndarray:
    """A bench-like gain sweep: 0.6 to 1.4 times the set's Fs in steps of 2 %."""
    fs = params["friction.Fs"]
    return np.round(fs * np.linspace(0.6, 1.4, 41), 6)


def synth_onset(params: Params, gains: Sequence[float] | None = None, *,
                offset: float = 10e-6, sensor: LaserSensor | None = None,
                t_pre: float = 2e-3, t_end: float = 0.01, seed: int | None = 0
                ) -> OnsetRecord:
    """Onset test: for each gain, the closed loop ``u = K sgn(v)`` without
    kick-off, switched on at ``t = 0`` with the valve at rest at
    ``x0 + offset``; ``t_pre`` seconds of pre-trigger samples come first.

    A bench armature never rests exactly at ``x0``, and exactly there the
    simulator keeps an ambiguous rest at rest (both directions possible), so
    the offset must not be zero. The valve starts when
    ``K + k |offset| > Fs``.
    """
    sensor = sensor or LaserSensor()
    _check_duration(t_end, sensor)
    x_rest = params.x0 + offset
    if offset == 0 or not params["plant.x_min"] < x_rest < params["plant.x_max"]:
        raise EmvaInputError(f"onset offset = {offset:g} m: expected a small nonzero offset "
                             f"from x0 inside the stroke")
    gains = default_gains(params) if gains is None else np.asarray(gains, dtype=float)
    rng = np.random.default_rng(seed)
    t_all = sensor.times(-t_pre, t_end)
    pre = t_all < 0
    t_run = t_all[~pre]
    runs = []
    for K in gains:
        traj = simulate(params, KeyOnLaw(float(K), kickoff=None), x_init=x_rest,
                        t_end=float(t_run[-1]), t_eval=t_run)
        x = np.concatenate([np.full(int(pre.sum()), x_rest), traj.x])
        runs.append(OnsetRun(float(K), t_all.copy(), sensor.measure(x, rng),
                             source="synth"))
    return OnsetRecord(tuple(runs), source=f"synth({params.source})")
