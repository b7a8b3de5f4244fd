"""The fitting problem: which parameters, in which coordinates, and the cost.

Fitted parameters are searched in log coordinates ``z = ln(theta /
theta_base)``, which keeps every value positive and makes the standard
errors relative. The search range of each parameter is ``theta_base * [1 -
bounds, 1 + bounds]``. A trial with ``Fs < Fc`` is evaluated with ``Fs =
Fc`` (the parameter set forbids static friction below Coulomb friction).
The local stage works in ``y`` with ``z = mid + half sin(y)``, so that the
unbounded Levenberg-Marquardt method stays in the box.

:class:`Evaluator` evaluates many trial points as tasks of a runner
(:mod:`emva.runner`); each task carries the problem and a share of the points.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import EmvaInputError
from ..params import SCHEMA, Params
from ..runner import Runner, serial
from .model import FreeExperiment, OnsetExperiment

__all__ = ["FitSpace", "Problem", "Evaluator", "resolve_names", "DEFAULT_FIT", "START_UNIT"]

DEFAULT_FIT = ("Fc", "Fs", "vs", "b")
_MODEL_SECTIONS = ("plant", "friction", "impact", "magnet")


def resolve_names(names: Iterable[str], option: str = "--fit") -> tuple[str, ...]:
    """``"Fc"`` -> ``"friction.Fc"``; dotted names are checked against the schema.

    ``option`` names the command-line option in the error messages.
    """
    numeric = {f"{s}.{k.name}" for s, keys in SCHEMA.items() for k in keys
               if k.kind is float}
    out: list[str] = []
    for raw in names:
        name = raw.strip()
        if not name:
            continue
        if "." not in name:
            hits = [d for d in numeric if d.split(".")[1] == name]
            if len(hits) > 1:  # a short name means the model's own parameter first
                hits = [d for d in hits if d.split(".")[0] in _MODEL_SECTIONS] or hits
            if len(hits) != 1:
                raise EmvaInputError(f"{option} {name}: unknown parameter; expected a name such "
                                     f"as Fc, Fs, vs, b or a dotted name such as plant.m")
            name = hits[0]
        elif name not in numeric:
            raise EmvaInputError(f"{option} {name}: not a numeric parameter of the schema")
        if name in out:
            raise EmvaInputError(f"{option} {raw}: given twice")
        out.append(name)
    if not out:
        raise EmvaInputError(f"{option}: give at least one parameter, e.g. {option} Fc,b")
    return tuple(out)


def short(name: str) -> str:
    return name.split(".", 1)[1]


@dataclass(frozen=True)
class FitSpace:
    """Fitted names, base values and the search box in ``z = ln(theta/base)``."""

    names: tuple[str, ...]
    base: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def around(cls, params: Params, names: Sequence[str], bounds: float) -> FitSpace:
        if not (math.isfinite(bounds) and 0 < bounds < 1):
            raise EmvaInputError(f"--bounds {bounds!r}: expected a fraction in (0, 1), "
                                 f"e.g. 0.5 for ±50 %")
        names = resolve_names(names)
        base = np.array([float(params[n]) for n in names])
        for n, b in zip(names, base, strict=True):
            if not b > 0:
                raise EmvaInputError(f"{n} = {b:g} in the base set: a fitted parameter must "
                                     f"be > 0 (its search range is relative)")
        lo = np.full(base.size, math.log(1 - bounds))
        hi = np.full(base.size, math.log(1 + bounds))
        return cls(tuple(names), base, lo, hi)

    @property
    def size(self) -> int:
        return len(self.names)

    def values(self, z: np.ndarray) -> np.ndarray:
        return self.base * np.exp(np.asarray(z, dtype=float))

    def z_of(self, values: np.ndarray) -> np.ndarray:
        return np.log(np.asarray(values, dtype=float) / self.base)

    def to_unbounded(self, z: np.ndarray) -> np.ndarray:
        """Coordinates ``y`` of the local stage: ``z = mid + half sin(y)`` keeps
        Levenberg-Marquardt (an unbounded method) inside the search box."""
        mid, half = 0.5 * (self.upper + self.lower), 0.5 * (self.upper - self.lower)
        return np.arcsin(np.clip((np.asarray(z) - mid) / half, -0.999, 0.999))

    def from_unbounded(self, y: np.ndarray) -> np.ndarray:
        mid, half = 0.5 * (self.upper + self.lower), 0.5 * (self.upper - self.lower)
        return mid + half * np.sin(y)

    def at_bound(self, z: np.ndarray, tol: float = 1e-3) -> list[str]:
        return [n for n, zi, lo, hi in zip(self.names, z, self.lower, self.upper, strict=True)
                if zi <= lo + tol or zi >= hi - tol]


#: Unit of the start-position nuisance parameters (m).
START_UNIT = 1e-6


@dataclass(frozen=True)
class Problem:
    """Base set, fitted space and the experiments fitted jointly.

    Besides ``z``, every run has a *start-position* nuisance ``u_k`` (µm):
    the run starts from its measured rest (or release) position plus
    ``u_k``. The measurement is the mean of ``n_k`` pre-trigger samples, so
    ``u_k`` has the prior variance ``sigma^2 / n_k``, added to the cost as
    one residual ``u_k sqrt(n_k w)`` per run (``w`` the mean sample
    weight). Without it, a start position off by a fraction of a µm near the
    onset threshold makes a run start in the model and not on the bench, and
    the fit distorts ``Fc`` and ``b`` to compensate. The global stage keeps
    ``u = 0``; the local stage and the statistics fit it.
    """

    base: Params
    space: FitSpace
    experiments: tuple[FreeExperiment | OnsetExperiment, ...]

    @property
    def runs_per_evaluation(self) -> int:
        return sum(e.n_runs for e in self.experiments)

    @property
    def n_residuals(self) -> int:
        """Data residuals (the prior rows of the nuisances not counted)."""
        return sum(e.n_samples for e in self.experiments)

    @property
    def n_starts(self) -> int:
        return self.runs_per_evaluation

    @property
    def mean_weight(self) -> float:
        """Mean trapezoid weight of a data residual (s)."""
        return sum(e.total_time for e in self.experiments) / self.n_residuals

    @property
    def prior_scale(self) -> np.ndarray:
        """Prior residual per µm of each start shift."""
        n = np.concatenate([e.release_samples for e in self.experiments]).astype(float)
        return START_UNIT * np.sqrt(n * self.mean_weight)

    def params_at(self, z: np.ndarray) -> Params:
        changes = dict(zip(self.space.names, self.space.values(z).tolist(), strict=True))
        fc = changes.get("friction.Fc", self.base["friction.Fc"])
        fs = changes.get("friction.Fs", self.base["friction.Fs"])
        if fs < fc:
            changes["friction.Fs"] = fc
            changes.setdefault("friction.Fc", fc)
        return self.base.replace(changes)

    def _split(self, u: np.ndarray | None) -> list[np.ndarray | None]:
        if u is None:
            return [None] * len(self.experiments)
        out, i = [], 0
        for e in self.experiments:
            out.append(np.asarray(u[i:i + e.n_runs]) * START_UNIT)
            i += e.n_runs
        return out

    def residuals(self, z: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """Data residuals followed by the prior residuals of the start shifts."""
        p = self.params_at(z)
        parts = [e.residuals(p, shifts=sh) for e, sh in zip(self.experiments, self._split(u),
                                                            strict=True)]
        prior = np.zeros(self.n_starts) if u is None else np.asarray(u) * self.prior_scale
        r = np.concatenate([*parts, prior])
        return np.nan_to_num(r, nan=1.0, posinf=1.0, neginf=-1.0)

    def run_residuals(self, z: np.ndarray, k: int, shift_um: float) -> np.ndarray:
        """Data residuals of run ``k`` (over all experiments) alone."""
        p = self.params_at(z)
        for e in self.experiments:
            if k < e.n_runs:
                return e.run_residuals(p, k, shift_um * START_UNIT)
            k -= e.n_runs
        raise IndexError(k)

    def run_slices(self) -> list[slice]:
        out, i = [], 0
        for e in self.experiments:
            for n in e.run_sizes:
                out.append(slice(i, i + n))
                i += n
        return out

    def data_cost(self, r: np.ndarray) -> float:
        d = r[: self.n_residuals]
        return float(d @ d)

    def cost(self, z: np.ndarray) -> float:
        return self.data_cost(self.residuals(z))


# -- evaluation as tasks of a runner ----------------------------------------------
def _problem_call(task: tuple) -> list[Any]:
    func, problem, items = task
    return [func(problem, item) for item in items]


def _costs(problem: Problem, z: np.ndarray) -> float:
    return problem.cost(z)


class Evaluator:
    """Evaluates trial points of a problem, counting model runs.

    Batches of points are tasks of ``runner`` (default: here), which keeps
    its workers for every stage (genetic algorithm, Jacobian, profiles).
    """

    def __init__(self, problem: Problem, runner: Runner | None = None) -> None:
        self.problem = problem
        self.runner = serial(runner)
        self.evaluations = 0
        self.extra_runs = 0

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    @property
    def model_runs(self) -> int:
        return self.evaluations * self.problem.runs_per_evaluation + self.extra_runs

    def residuals(self, z: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        self.evaluations += 1
        return self.problem.residuals(z, u)

    def map(self, func: Callable[[Problem, Any], Any], items: Sequence[Any],
            evaluations_each: Callable[[Any], int] | None = None, *,
            stage: str = "evaluations", tasks: int | None = None) -> list[Any]:
        """``[func(problem, item) for item in items]`` in ``tasks`` batches
        (default: one per worker), a stage of the runner.

        ``evaluations_each(result)`` tells how many cost evaluations one call
        made (default 1), for the run count.
        """
        items = list(items)
        n = max(1, min(len(items), tasks or self.runner.workers))
        chunks = [items[i::n] for i in range(n)]
        parts = self.runner.map(_problem_call, [(func, self.problem, c) for c in chunks],
                                stage=stage)
        results: list[Any] = [None] * len(items)
        for i, part in enumerate(parts):
            results[i::n] = part
        count = evaluations_each or (lambda _r: 1)
        self.evaluations += sum(count(r) for r in results)
        return results

    def costs(self, Z: np.ndarray, *, stage: str = "evaluations") -> np.ndarray:
        return np.asarray(self.map(_costs, list(np.atleast_2d(Z)), stage=stage), dtype=float)
