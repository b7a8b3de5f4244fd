"""The two experiments as models: residuals of a parameter set against a record.

Residuals are ``(x_model - x_exp) * sqrt(w)`` with trapezoid weights ``w``
(s), so that their sum of squares is the paper's cost
``J = ∫ (x_model - x_exp)^2 dt`` (m² s) of that record.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control import OPEN_LOOP, KeyOnLaw
from ..params import Params
from ..simulate import Plant, Trajectory, simulate
from .data import FreeRecord, OnsetRecord, OnsetRun

__all__ = ["FreeExperiment", "OnsetExperiment", "trapezoid_weights"]


def trapezoid_weights(t: np.ndarray) -> np.ndarray:
    """Weights ``w`` with ``sum(w * f) ≈ ∫ f dt`` on the samples ``t``."""
    w = np.zeros_like(t)
    d = np.diff(t)
    w[:-1] += 0.5 * d
    w[1:] += 0.5 * d
    return w


def _fill(x: np.ndarray, n: int) -> np.ndarray:
    """A run that ended early (status other than completed) holds its last value."""
    if x.size >= n:
        return x
    last = x[-1] if x.size else np.nan
    return np.concatenate([x, np.full(n - x.size, last)])


def _release_point(params: Params, x: float) -> float:
    return float(np.clip(x, params["plant.x_min"], params["plant.x_max"]))


@dataclass(frozen=True)
class FreeExperiment:
    """Free response: the model is released at the first fitted sample from
    :attr:`FreeRecord.x_release` (clipped to the stroke) with the recorded
    ``v`` there, or at rest."""

    record: FreeRecord

    @property
    def n_runs(self) -> int:
        return 1

    @property
    def n_samples(self) -> int:
        return int(np.count_nonzero(self.record.fit_mask))

    @property
    def total_time(self) -> float:
        t = self.record.t[self.record.fit_mask]
        return float(t[-1] - t[0])

    @property
    def run_sizes(self) -> list[int]:
        return [self.n_samples]

    @property
    def release_samples(self) -> np.ndarray:
        """Samples averaged into the release position (one entry per run)."""
        return np.array([max(int(np.count_nonzero(self.record.t < 0)), 1)])

    def simulate(self, params: Params, plant: Plant | None = None,
                 shift: float = 0.0) -> Trajectory:
        rec = self.record
        m = rec.fit_mask
        t = rec.t[m]
        v0 = float(rec.v[m][0]) if rec.v is not None else 0.0
        x_init = _release_point(params, rec.x_release + shift)
        return simulate(params, OPEN_LOOP, x_init=x_init, v_init=v0, t_start=float(t[0]),
                        t_end=float(t[-1]), t_eval=t, plant=plant)

    def residuals(self, params: Params, plant: Plant | None = None,
                  shifts: np.ndarray | None = None) -> np.ndarray:
        """Residuals; ``shifts`` (m, one per run) moves the release position."""
        return self.run_residuals(params, 0, 0.0 if shifts is None else float(shifts[0]), plant)

    def run_residuals(self, params: Params, k: int, shift: float = 0.0,
                      plant: Plant | None = None) -> np.ndarray:
        m = self.record.fit_mask
        x = _fill(self.simulate(params, plant, shift).x, self.n_samples)
        return (x - self.record.x[m]) * np.sqrt(trapezoid_weights(self.record.t[m]))


@dataclass(frozen=True)
class OnsetExperiment:
    """Onset test: each run is the loop ``u = K sgn(v)`` without kick-off,
    started at ``t = 0`` from the run's rest position (mean of its
    pre-trigger samples); only samples with ``t >= 0`` enter the cost."""

    record: OnsetRecord

    @property
    def n_runs(self) -> int:
        return len(self.record.runs)

    @property
    def n_samples(self) -> int:
        return int(sum(int(r.fit_mask.sum()) for r in self.record.runs))

    @property
    def total_time(self) -> float:
        return float(sum(r.t[r.fit_mask][-1] - r.t[r.fit_mask][0] for r in self.record.runs))

    @property
    def release_samples(self) -> np.ndarray:
        return np.array([max(int(np.count_nonzero(r.t < 0)), 1) for r in self.record.runs])

    def simulate_run(self, params: Params, run: OnsetRun, plant: Plant | None = None,
                     shift: float = 0.0) -> Trajectory:
        t = run.t[run.fit_mask]
        return simulate(params, KeyOnLaw(run.K, kickoff=None),
                        x_init=_release_point(params, run.x_rest + shift), t_start=0.0,
                        t_end=float(t[-1]), t_eval=t, plant=plant)

    def residuals(self, params: Params, plant: Plant | None = None,
                  shifts: np.ndarray | None = None) -> np.ndarray:
        """Residuals; ``shifts`` (m, one per run) moves the rest positions."""
        return np.concatenate([
            self.run_residuals(params, k, 0.0 if shifts is None else float(shifts[k]), plant)
            for k in range(self.n_runs)])

    def run_residuals(self, params: Params, k: int, shift: float = 0.0,
                      plant: Plant | None = None) -> np.ndarray:
        run = self.record.runs[k]
        m = run.fit_mask
        x = _fill(self.simulate_run(params, run, plant, shift).x, int(m.sum()))
        return (x - run.x[m]) * np.sqrt(trapezoid_weights(run.t[m]))

    @property
    def run_sizes(self) -> list[int]:
        return [int(r.fit_mask.sum()) for r in self.record.runs]

    def started(self) -> np.ndarray:
        """Which runs left their rest position in the data: by more than ten
        times the pre-trigger noise, and at least 50 µm."""
        out = []
        for r in self.record.runs:
            pre = r.x[r.t < 0]
            noise = float(np.std(pre)) if pre.size > 2 else 0.0
            out.append(np.max(np.abs(r.x[r.fit_mask] - r.x_rest)) > max(50e-6, 10 * noise))
        return np.array(out, dtype=bool)

    def bracket(self, params: Params) -> tuple[float, float]:
        """Interval of ``Fs`` the outcomes imply by the sticking rule alone.

        A run at rest at ``x_r`` starts when ``K + k |x_r - x0| > Fs`` (the
        control and the spring on the easier side; coil bounds not
        binding), so ``Fs`` lies between the largest such force of a run that
        stayed and the smallest of a run that started (either end may be
        open: ``0`` or ``inf``). Each force is widened by three standard
        errors of its measured rest position (``k std / sqrt(n_pre)``).
        """
        k = params["plant.k"]
        force, spread = [], []
        for r in self.record.runs:
            pre = r.x[r.t < 0]
            se = float(np.std(pre) / np.sqrt(pre.size)) if pre.size > 2 else 0.0
            force.append(r.K + k * abs(r.x_rest - params.x0))
            spread.append(3.0 * k * se)
        f, d = np.array(force), np.array(spread)
        moved = self.started()
        lo = float((f - d)[~moved].max()) if np.any(~moved) else 0.0
        hi = float((f + d)[moved].min()) if np.any(moved) else float("inf")
        return lo, hi
