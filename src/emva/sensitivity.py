"""Sensitivity of the free response to the parameters (§III-E, eq. (6), Figs. 3-4).

The free response is the valve released at rest from the closed stop, as in
the identification experiment. Index (6) compares a perturbed response with
the nominal one:

    e = 100 % * mean_t [ ((x - x_n) / X)^2 + ((v - v_n) / V)^2 ]

with ``X = max |x_n|`` and ``V = max |v_n|`` (the paper's normalisation by
the largest nominal position and speed), the mean taken over the free
oscillation: from the release until the nominal valve sticks (its first
``stick`` event; :func:`oscillation_time`). After that every response is
constant, and a longer horizon would let the rest position, which jumps
when a parameter changes the number of half-cycles, dominate the index.
It is exactly zero at the nominal point.

:func:`one_at_a_time` varies each parameter alone over ``±range`` (Fig. 3)
and ranks them; :func:`all_together` varies the friction
parameters together (Fig. 4); :func:`sobol` adds global first-order and
total indices (SALib) over the same box.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .control import OPEN_LOOP
from .errors import EmvaInputError
from .params import Params
from .runner import Runner, serial
from .simulate import Plant, Trajectory, simulate

__all__ = ["DEFAULT_NAMES", "FRICTION_NAMES", "SensitivityResult", "SobolResult",
           "TogetherResult", "free_response", "sensitivity_index", "one_at_a_time",
           "all_together", "sobol", "sensitivity_analysis", "oscillation_time"]

DEFAULT_NAMES = ("plant.m", "plant.k", "friction.Fc", "friction.Fs", "friction.vs",
                 "friction.b")
FRICTION_NAMES = ("friction.Fc", "friction.Fs", "friction.vs", "friction.b")


def _check(range_: float, steps: int) -> None:
    if not (math.isfinite(range_) and 0 < range_ < 1):
        raise EmvaInputError(f"--range {range_!r}: expected a fraction in (0, 1), e.g. 0.2")
    if steps < 3 or steps % 2 == 0:
        raise EmvaInputError(f"--steps {steps}: expected an odd number >= 3 (the grid "
                             f"includes the nominal point)")


def oscillation_time(params: Params, limit: float = 1.0) -> float:
    """Time from the release at the closed stop until the free valve sticks."""
    traj = simulate(params, OPEN_LOOP, x_init=params["plant.x_min"], t_end=limit)
    stick = traj.events.of_kind("stick", "rest_on_stop")
    return float(stick.t[0]) if len(stick) else limit


def free_response(params: Params, *, t_end: float | None = None, rate: float = 10_000.0,
                  plant: Plant | None = None) -> Trajectory:
    """The valve released at rest from the closed stop, sampled at ``rate``
    up to ``t_end`` (default: :func:`oscillation_time`)."""
    if t_end is None:
        t_end = oscillation_time(params)
    if not (math.isfinite(t_end) and t_end > 0):
        raise EmvaInputError(f"--t-end {t_end!r}: expected a duration > 0 s")
    t = np.arange(int(round(t_end * rate)) + 1) / rate
    return simulate(params, OPEN_LOOP, x_init=params["plant.x_min"], t_end=float(t[-1]),
                    t_eval=t, plant=plant)


def sensitivity_index(nominal: Trajectory, perturbed: Trajectory) -> float:
    """Index (6) in percent between two responses on the same samples."""
    if nominal.t.shape != perturbed.t.shape:
        raise EmvaInputError("sensitivity index: the two responses must share their samples")
    X = float(np.max(np.abs(nominal.x)))
    V = float(np.max(np.abs(nominal.v)))
    e = ((perturbed.x - nominal.x) / X) ** 2 + ((perturbed.v - nominal.v) / V) ** 2
    return 100.0 * float(np.mean(e))


def _short(name: str) -> str:
    return name.split(".", 1)[-1]


def _perturbed(params: Params, factors: dict[str, float]) -> Params:
    changes = {n: params[n] * f for n, f in factors.items()}
    fc = changes.get("friction.Fc", params["friction.Fc"])
    if changes.get("friction.Fs", params["friction.Fs"]) < fc:
        raise EmvaInputError(f"sensitivity: the perturbation makes Fs < Fc ({changes}); "
                             f"lower --range")
    return params.replace(changes)


@dataclass(frozen=True)
class TogetherResult:
    """Fig. 4: every listed parameter scaled by ``1 + delta`` together."""

    names: tuple[str, ...]
    deltas: np.ndarray
    index: np.ndarray
    responses: tuple[Trajectory, ...]

    def to_dict(self) -> dict:
        return {"names": [_short(n) for n in self.names], "deltas": self.deltas.tolist(),
                "index_percent": self.index.tolist()}


@dataclass(frozen=True)
class SobolResult:
    """First-order ``S1`` and total ``ST`` Sobol indices of index (6)."""

    names: tuple[str, ...]
    S1: np.ndarray
    ST: np.ndarray
    S1_conf: np.ndarray
    ST_conf: np.ndarray
    n_base: int
    model_runs: int

    def to_dict(self) -> dict:
        return {_short(n): {"S1": float(a), "ST": float(b), "S1_conf": float(c),
                            "ST_conf": float(d)}
                for n, a, b, c, d in zip(self.names, self.S1, self.ST, self.S1_conf,
                                         self.ST_conf, strict=True)} | {
            "n_base": self.n_base, "model_runs": self.model_runs}


@dataclass(frozen=True)
class SensitivityResult:
    """Index (6) on a grid of relative changes for each parameter alone.

    ``index[name][j]`` is the index at ``1 + deltas[j]``; ``ranking`` orders
    the parameters by their largest index over the grid (largest first).
    """

    params: Params
    names: tuple[str, ...]
    deltas: np.ndarray
    index: dict[str, np.ndarray]
    nominal: Trajectory
    together: TogetherResult | None = None
    sobol: SobolResult | None = None
    model_runs: int = 0
    settings: dict = field(default_factory=dict)

    @property
    def ranking(self) -> list[str]:
        return sorted(self.names, key=lambda n: (-float(np.max(self.index[n])), n))

    def largest(self, within: float | None = None) -> float:
        """Largest one-at-a-time index, over ``|delta| <= within`` if given."""
        m = np.ones_like(self.deltas, dtype=bool) if within is None else \
            np.abs(self.deltas) <= within + 1e-12
        return float(max(np.max(v[m]) for v in self.index.values()))

    def to_dict(self) -> dict:
        out = {
            "deltas": self.deltas.tolist(),
            "index_percent": {_short(n): self.index[n].tolist() for n in self.names},
            "ranking": [_short(n) for n in self.ranking],
            "max_index_percent": {_short(n): float(np.max(self.index[n]))
                                  for n in self.names},
            "model_runs": self.model_runs, "settings": self.settings,
        }
        if self.together is not None:
            out["together"] = self.together.to_dict()
        if self.sobol is not None:
            out["sobol"] = self.sobol.to_dict()
        return out

    def table(self) -> str:
        head = "param  " + "".join(f"{100 * d:>+8.0f}%" for d in self.deltas)
        rows = [head]
        for n in self.ranking:
            rows.append(f"{_short(n):<7}" + "".join(f"{v:>9.3g}" for v in self.index[n]))
        return "\n".join(rows)

    def to_csv(self, path: str | Path) -> None:
        """The one-at-a-time table: ``delta`` then one column per parameter (%)."""
        from .identification.data import write_csv

        write_csv(path, {"delta": self.deltas} | {_short(n): self.index[n] for n in self.names})

    def plot(self, path: str | Path | None = None):
        from .plotting.identification import plot_sensitivity

        return plot_sensitivity(self, path)


def _index_chunk(task: tuple) -> list[float]:
    params, factor_sets, nominal, t_end, rate = task
    return [sensitivity_index(nominal, free_response(_perturbed(params, f), t_end=t_end,
                                                     rate=rate)) for f in factor_sets]


#: perturbed runs per task (each a few milliseconds)
_CHUNK = 16


def _indices(params: Params, factor_sets: list[dict[str, float]], nominal: Trajectory,
             t_end: float, rate: float, runner: Runner | None, stage: str) -> np.ndarray:
    """Index (6) of each perturbation, in chunks as tasks of ``runner``."""
    tasks = [(params, factor_sets[i:i + _CHUNK], nominal, t_end, rate)
             for i in range(0, len(factor_sets), _CHUNK)]
    parts = serial(runner).map(_index_chunk, tasks, stage=stage)
    return np.asarray([v for part in parts for v in part], dtype=float)


def one_at_a_time(params: Params, names: Sequence[str] = DEFAULT_NAMES, *,
                  range_: float = 0.2, steps: int = 9, t_end: float | None = None,
                  rate: float = 10_000.0, runner: Runner | None = None) -> SensitivityResult:
    """Index (6) for each parameter varied alone over ``1 + linspace(-range, range, steps)``;
    the runs are tasks of ``runner`` (default: here)."""
    _check(range_, steps)
    nominal = free_response(params, t_end=t_end, rate=rate)
    t_end = float(nominal.t[-1])
    deltas = np.linspace(-range_, range_, steps)
    cells = [(name, j) for name in names for j, d in enumerate(deltas) if d != 0]
    values = _indices(params, [{name: 1 + float(deltas[j])} for name, j in cells], nominal,
                      t_end, rate, runner, "one at a time")
    index: dict[str, np.ndarray] = {name: np.zeros(steps) for name in names}
    for (name, j), v in zip(cells, values, strict=True):
        index[name][j] = v
    runs = 1 + len(cells)
    return SensitivityResult(params, tuple(names), deltas, index, nominal, model_runs=runs,
                             settings={"range": range_, "steps": steps, "t_end": t_end,
                                       "rate": rate})


def all_together(params: Params, names: Sequence[str] = FRICTION_NAMES, *,
                 range_: float = 0.2, t_end: float | None = None, rate: float = 10_000.0
                 ) -> TogetherResult:
    """Every parameter in ``names`` scaled by ``1 - range`` and ``1 + range`` together."""
    nominal = free_response(params, t_end=t_end, rate=rate)
    t_end = float(nominal.t[-1])
    deltas = np.array([range_, -range_])
    resp = tuple(free_response(_perturbed(params, {n: 1 + d for n in names}), t_end=t_end,
                               rate=rate) for d in deltas)
    idx = np.array([sensitivity_index(nominal, r) for r in resp])
    return TogetherResult(tuple(names), deltas, idx, (nominal, *resp))


def sobol(params: Params, names: Sequence[str] = DEFAULT_NAMES, *, range_: float = 0.2,
          n_base: int = 256, t_end: float | None = None, rate: float = 10_000.0,
          seed: int | None = 0, runner: Runner | None = None) -> SobolResult:
    """Sobol indices (SALib, Saltelli sampling) of index (6) over the box
    ``params * [1 - range, 1 + range]``; ``n_base`` is a power of two. The
    runs are tasks of ``runner`` (default: here)."""
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    if n_base < 8 or n_base & (n_base - 1):
        raise EmvaInputError(f"--sobol {n_base}: expected a power of two >= 8")
    names = tuple(names)
    problem = {"num_vars": len(names), "names": list(names),
               "bounds": [[1 - range_, 1 + range_]] * len(names)}
    X = sobol_sample.sample(problem, n_base, calc_second_order=False, seed=seed)
    nominal = free_response(params, t_end=t_end, rate=rate)
    t_end = float(nominal.t[-1])
    Y = _indices(params, [{n: float(v) for n, v in zip(names, row, strict=True)} for row in X],
                 nominal, t_end, rate, runner, "sobol")
    Si = sobol_analyze.analyze(problem, Y, calc_second_order=False, seed=seed)
    return SobolResult(names, np.asarray(Si["S1"]), np.asarray(Si["ST"]),
                       np.asarray(Si["S1_conf"]), np.asarray(Si["ST_conf"]), n_base,
                       int(X.shape[0]) + 1)


def sensitivity_analysis(params: Params, names: Sequence[str] = DEFAULT_NAMES, *,
                range_: float = 0.2, steps: int = 9, together: Sequence[str] = FRICTION_NAMES,
                sobol_n: int = 0, t_end: float | None = None, rate: float = 10_000.0,
                seed: int | None = 0, runner: Runner | None = None) -> SensitivityResult:
    """One-at-a-time indices, the all-together responses and, with
    ``sobol_n > 0``, Sobol indices: everything ``emva sensitivity`` reports."""
    res = one_at_a_time(params, names, range_=range_, steps=steps, t_end=t_end, rate=rate,
                        runner=runner)
    t_end = res.settings["t_end"]
    tog = all_together(params, together, range_=range_, t_end=t_end, rate=rate) \
        if together else None
    sob = sobol(params, names, range_=range_, n_base=sobol_n, t_end=t_end, rate=rate,
                seed=seed, runner=runner) if sobol_n else None
    runs = res.model_runs + (2 if tog else 0) + (sob.model_runs if sob else 0)
    settings = dict(res.settings, together=[_short(n) for n in together], sobol_n=sobol_n)
    return SensitivityResult(params, res.names, res.deltas, res.index, res.nominal, tog, sob,
                             runs, settings)
