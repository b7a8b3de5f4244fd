"""Result objects of an identification: values, uncertainty, export."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tomli_w

from ..params import Params
from .data import FreeRecord, OnsetRecord, write_atomic, write_csv
from .uncertainty import Profile

__all__ = ["FittedParameter", "Identification", "StageReport"]


@dataclass(frozen=True)
class FittedParameter:
    """One fitted value with its standard error and 95 % interval.

    ``interval`` is the profile-of-J interval when profiles were computed,
    else ``value * exp(±1.96 rel_stderr)``. ``determined`` is False when the
    data do not pin the parameter down (see the warnings).
    """

    name: str
    value: float
    stderr: float
    rel_stderr: float
    interval: tuple[float, float]
    determined: bool
    start: float

    def to_dict(self) -> dict:
        return {"value": self.value, "stderr": self.stderr, "rel_stderr": self.rel_stderr,
                "interval95": list(self.interval), "determined": self.determined,
                "start": self.start}


@dataclass(frozen=True)
class StageReport:
    """Cost reached, model runs and wall time of one stage."""

    name: str
    J: float
    model_runs: int
    seconds: float
    message: str

    def to_dict(self) -> dict:
        return {"stage": self.name, "J": self.J, "model_runs": self.model_runs,
                "seconds": self.seconds, "message": self.message}


@dataclass(frozen=True)
class Identification:
    """What :func:`~emva.identification.identify` found.

    ``J`` is the paper's cost ``∫ (x_model - x_exp)^2 dt`` summed over the
    records (m² s); ``noise_std`` the residual standard deviation per sample
    (m), comparable with the sensor noise; ``params`` the complete fitted set;
    ``start_shifts`` (m) the fitted corrections of each run's measured start
    position (free response first, then the onset runs); ``onset_bracket``
    the interval of ``Fs`` (N) that the onset outcomes give by the sticking
    rule alone (which runs started), when there are onset data.
    """

    base: Params
    params: Params
    fitted: dict[str, FittedParameter]
    names: tuple[str, ...]
    correlation: np.ndarray
    J: float
    J_base: float
    n_samples: int
    noise_std: float
    model_runs: int
    elapsed: float
    stages: tuple[StageReport, ...]
    profiles: tuple[Profile, ...]
    warnings: tuple[str, ...]
    start_shifts: np.ndarray | None = None
    onset_bracket: tuple[float, float] | None = None
    free: FreeRecord | None = None
    onset: OnsetRecord | None = None

    def __getitem__(self, short_name: str) -> FittedParameter:
        return self.fitted[short_name]

    def to_dict(self) -> dict:
        shorts = list(self.fitted)
        return {
            "fitted": {k: v.to_dict() for k, v in self.fitted.items()},
            "correlation": {a: {b: _num(self.correlation[i, j]) for j, b in enumerate(shorts)}
                            for i, a in enumerate(shorts)},
            "J": self.J, "J_base": self.J_base, "noise_std": self.noise_std,
            "n_samples": self.n_samples, "model_runs": self.model_runs,
            "seconds": self.elapsed, "stages": [s.to_dict() for s in self.stages],
            "profiles": {p.name.split(".", 1)[1]: p.to_dict() for p in self.profiles},
            "warnings": list(self.warnings),
            "onset_bracket": None if self.onset_bracket is None else list(self.onset_bracket),
            "start_shifts": [] if self.start_shifts is None else self.start_shifts.tolist(),
            "data": {"free": self.free.source if self.free else None,
                     "onset": self.onset.source if self.onset else None},
        }

    def table(self) -> str:
        """The fitted values as an aligned text table."""
        rows = [f"{'param':<7}{'start':>11}{'fitted':>12}{'stderr':>11}{'rel':>8}"
                f"{'95 % interval':>26}  determined"]
        for k, f in self.fitted.items():
            rel = f"{100 * f.rel_stderr:.2f}%" if math.isfinite(f.rel_stderr) else "inf"
            ci = f"[{f.interval[0]:.4g}, {f.interval[1]:.4g}]"
            rows.append(f"{k:<7}{f.start:>11.5g}{f.value:>12.6g}{f.stderr:>11.3g}{rel:>8}"
                        f"{ci:>26}  {'yes' if f.determined else 'NO'}")
        return "\n".join(rows)

    def to_csv(self, path: str | Path) -> None:
        """The fitted table as CSV: name, value, stderr, rel_stderr, interval, flag."""
        f = list(self.fitted.values())
        write_csv(path, {
            "value": np.array([p.value for p in f]),
            "stderr": np.array([p.stderr for p in f]),
            "rel_stderr": np.array([p.rel_stderr for p in f]),
            "lower95": np.array([p.interval[0] for p in f]),
            "upper95": np.array([p.interval[1] for p in f]),
            "determined": np.array([float(p.determined) for p in f]),
        }, index=("name", [p.name for p in f]))

    def to_toml(self) -> str:
        """The complete fitted parameter set, with its provenance."""
        d = self.params.to_dict()
        sources = ", ".join(s for s in (self.free and self.free.source,
                                        self.onset and self.onset.source) if s)
        fitted = ", ".join(f"{k} = {v.value:.6g} ± {v.stderr:.2g}" for k, v in
                           self.fitted.items())
        d["meta"]["provenance"] = (f"emva identify from {sources} starting from "
                                   f"{self.base.source}: {fitted}; J = {self.J:.4g} m^2 s")
        return tomli_w.dumps(d)

    def write_toml(self, path: str | Path) -> None:
        write_atomic(path, self.to_toml())

    def plot(self, path: str | Path | None = None):
        from ..plotting.identification import plot_identification

        return plot_identification(self, path)

    def plot_profiles(self, path: str | Path | None = None):
        from ..plotting.identification import plot_profiles

        return plot_profiles(self, path)


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None
