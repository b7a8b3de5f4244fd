"""The key-on strategies head to head: table, robustness, detuning, time-energy front.

:func:`compare_strategies` runs every strategy of :func:`default_strategies`
on the nominal valve (ideal loop and virtual bench), under one seeded Monte
Carlo shared by all of them (friction, ``k`` and ``m`` uniform within the
``[strategies]`` fractions; the resonance strategy stays tuned on the
nominal model), against the detuning ``f_drive / f_n``, and along each
strategy's own parameter (``K`` of the paper's law, ``F_r`` of the
resonance), with the current-limit bound as the frontier. The samples are
drawn here from the seed and evaluated in chunks, on local processes or a
dask scheduler: the numbers do not depend on where they ran.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..control import KeyOnLaw
from ..errors import ParameterError
from ..params import Params
from ..robustness import Distribution, _draw
from ..runner import Runner
from ..simulate import Plant
from .energy import ENERGY_KIND
from .laws import BoundLaw, ResonanceLaw, natural_frequency
from .run import Strategy, StrategyRun, run_strategy

__all__ = ["FrontPoint", "StrategyComparison", "StrategyRow", "compare_strategies",
           "default_strategies", "detuning_sweep", "strategy_monte_carlo", "time_energy_front",
           "uncertainty_distributions"]

#: f_drive / f_n of the detuning sweep
DEFAULT_RATIOS = tuple(np.round(np.linspace(0.8, 1.2, 21), 6))


def default_strategies(params: Params, *, K: float | None = None, force: float | None = None,
                       ratio: float | None = None, duty: float | None = None,
                       phase: float | None = None, target: str | None = None) -> list[Strategy]:
    """The four strategies at the parameter set's settings.

    The paper's law and the energy law at ``K`` (default ``control.K``) with
    the ``[control]`` kick-off; the resonance excitation of ``[strategies]``
    (tuned on this set's natural frequency); the current-limit bound.
    """
    K = params["control.K"] if K is None else float(K)
    base = KeyOnLaw.from_params(params, K=K)
    res = ResonanceLaw.from_params(params, force=force, ratio=ratio, duty=duty, phase=phase,
                                   target=target)
    f_n = natural_frequency(params)
    bound = BoundLaw.from_params(params, target=target)
    res_setting = (f"F_r = {res.force:g} N, f = {res.frequency / f_n:.3g} f_n "
                   f"({res.frequency:.1f} Hz), duty {res.duty:g}, phase {res.phase:g}")
    return [
        Strategy("paper", f"K = {K:g} N", KeyOnLaw(K, "paper", base.eps, base.kickoff)),
        Strategy("energy", f"K = {K:g} N", KeyOnLaw(K, "energy", base.eps, base.kickoff)),
        Strategy("resonance", res_setting, res),
        Strategy("bound", f"Imax = {params['magnet.Imax']:g} A", bound),
    ]


def uncertainty_distributions(params: Params, only: str | None = None) -> list[Distribution]:
    """Friction, ``k`` and ``m`` uniform within the ``[strategies]`` fractions
    (``only = "friction"`` or ``"plant"``: just those)."""
    out = []
    spans = {"friction.Fc": "mc_friction", "friction.Fs": "mc_friction",
             "friction.vs": "mc_friction", "friction.b": "mc_friction",
             "plant.k": "mc_stiffness", "plant.m": "mc_mass"}
    for key, rel_key in spans.items():
        rel = params[f"strategies.{rel_key}"]
        if only is not None and not key.startswith(only + "."):
            continue
        if rel > 0 and params[key] > 0:
            out.append(Distribution(key, "uniform", params[key] * (1 - rel),
                                    params[key] * (1 + rel)))
    return out


# -- Monte Carlo --------------------------------------------------------------


@dataclass(frozen=True)
class StrategyMonteCarlo:
    """Per strategy and sample: spec met, entry, ``t_k`` and strokes."""

    strategies: tuple[str, ...]
    ok: np.ndarray  # (strategies, samples) bool
    reached: np.ndarray
    t_k: np.ndarray  # NaN without entry
    strokes: np.ndarray
    seed: int
    rejected: int
    simulator: str = "ideal"

    @property
    def samples(self) -> int:
        return int(self.ok.shape[1])

    def success(self) -> np.ndarray:
        return self.ok.mean(axis=1)

    def t_k_quantile(self, q: float) -> np.ndarray:
        """Quantile of ``t_k`` over all samples, one that never enters counting as infinite."""
        t = np.where(self.reached, self.t_k, np.inf)
        return np.quantile(t, q, axis=1, method="inverted_cdf")


def _mc_chunk(job: tuple) -> tuple[np.ndarray, ...]:
    sets, strategies, target, bench = job
    n, m = len(strategies), len(sets)
    ok = np.zeros((n, m), dtype=bool)
    reached = np.zeros((n, m), dtype=bool)
    t_k = np.full((n, m), np.nan)
    strokes = np.zeros((n, m), dtype=np.int64)
    for j, p in enumerate(sets):
        plant = Plant.from_params(p)
        for i, s in enumerate(strategies):
            r = run_strategy(p, s, bench=bench, target=target, samples=2, plant=plant,
                             measure_energy=False)
            ok[i, j], reached[i, j], t_k[i, j], strokes[i, j] = (r.spec_ok, r.reached, r.t_k,
                                                                  r.strokes)
    return ok, reached, t_k, strokes


def _map(jobs: list, runner: Runner | None) -> list:
    if runner is None:
        return [_mc_chunk(j) for j in jobs]
    return runner.map(_mc_chunk, jobs, stage="strategies")


def strategy_monte_carlo(params: Params, strategies: Sequence[Strategy], *, samples: int = 1000,
                         seed: int = 0, target: str | None = None, runner: Runner | None = None,
                         chunk: int = 25,
                         only: str | None = None, bench: bool = False) -> StrategyMonteCarlo:
    """Every strategy on the same seeded parameter sets, on the ideal loop (or
    the virtual bench with ``bench``); ``only`` as in :func:`uncertainty_distributions`."""
    if samples < 1:
        raise ParameterError(f"samples = {samples}: expected at least 1")
    dists = uncertainty_distributions(params, only)
    if dists:
        sets, _, rejected = _draw(params, dists, samples, seed)
    else:
        sets, rejected = [params] * samples, 0
    strategies = list(strategies)
    jobs = [(sets[i:i + chunk], strategies, target, bench) for i in range(0, samples, chunk)]
    parts = _map(jobs, runner)
    cat = [np.concatenate([p[k] for p in parts], axis=1) for k in range(4)]
    return StrategyMonteCarlo(tuple(s.name for s in strategies), *cat, seed=seed,
                              rejected=rejected, simulator="bench" if bench else "ideal")


def frequency_spread(params: Params) -> tuple[float, float]:
    """Least and largest ``f_n`` of the Monte Carlo's ``k`` and ``m`` over the nominal."""
    k, m = params["strategies.mc_stiffness"], params["strategies.mc_mass"]
    return math.sqrt((1 - k) / (1 + m)), math.sqrt((1 + k) / (1 - m))


# -- detuning and the time-energy front --------------------------------------


@dataclass(frozen=True)
class DetuningSweep:
    """Resonance against ``f_drive / f_n``: nominal ``t_k`` and Monte Carlo success."""

    ratios: np.ndarray
    nominal: list[StrategyRun]
    success: np.ndarray  # per ratio, over the Monte Carlo samples (NaN if none)
    t_k_median: np.ndarray
    samples: int

    def rows(self) -> list[dict]:
        return [{"ratio": float(q), "nominal_reached": r.reached,
                 "nominal_t_k": None if not r.reached else r.t_k,
                 "success": None if math.isnan(s) else float(s),
                 "t_k_median": None if not math.isfinite(t) else float(t)}
                for q, r, s, t in zip(self.ratios, self.nominal, self.success,
                                      self.t_k_median, strict=True)]


def detuning_sweep(params: Params, ratios: Sequence[float] = DEFAULT_RATIOS, *,
                   samples: int = 200, seed: int = 0, target: str | None = None,
                   runner: Runner | None = None,
                   **resonance) -> DetuningSweep:
    """The resonance strategy with its frequency off by ``ratio`` (nominal tuning)."""
    ratios = np.asarray([float(q) for q in ratios])
    strategies = [Strategy("resonance", f"f = {q:g} f_n",
                           ResonanceLaw.from_params(params, ratio=q, target=target, **resonance))
                  for q in ratios]
    nominal = [run_strategy(params, s, target=target, samples=2, measure_energy=False)
               for s in strategies]
    if samples > 0:
        mc = strategy_monte_carlo(params, strategies, samples=samples, seed=seed, target=target,
                                  runner=runner)
        success = mc.success()
        med = mc.t_k_quantile(0.5)
    else:
        success = np.full(ratios.size, np.nan)
        med = np.full(ratios.size, np.nan)
    return DetuningSweep(ratios, nominal, success, med, samples)


@dataclass(frozen=True)
class FrontPoint:
    """One run of the time-energy front: a strategy at one value of its parameter."""

    strategy: str
    parameter: str
    value: float
    ideal: StrategyRun
    bench: StrategyRun | None

    def to_dict(self) -> dict:
        return {"strategy": self.strategy, "parameter": self.parameter, "value": self.value,
                "ideal": self.ideal.to_dict(),
                "bench": None if self.bench is None else self.bench.to_dict()}


def front_values(params: Params, n: int = 12) -> np.ndarray:
    """Force levels of the front: from just above static friction to 5 ``Fs`` (geometric)."""
    fs = max(params["friction.Fs"], 1.0)
    return np.geomspace(1.1 * fs, 5.0 * fs, n)


def time_energy_front(params: Params, values: Sequence[float] | None = None, *,
                      bench: bool = True, target: str | None = None) -> list[FrontPoint]:
    """``t_k`` and supply energy as ``K`` (paper's law, energy law) and ``F_r``
    (resonance) sweep ``values``; the bound closes the list."""
    values = front_values(params) if values is None else np.asarray(values, dtype=float)
    base = KeyOnLaw.from_params(params)
    runs = []
    for v in values:
        for name, law in (("paper", KeyOnLaw(v, "paper", base.eps, base.kickoff)),
                          ("energy", KeyOnLaw(v, "energy", base.eps, base.kickoff)),
                          ("resonance", ResonanceLaw.from_params(params, force=v,
                                                                 target=target))):
            runs.append((name, "F_r" if name == "resonance" else "K", float(v),
                         Strategy(name, f"{v:g} N", law)))
    runs.append(("bound", "Imax", params["magnet.Imax"],
                 Strategy("bound", f"Imax = {params['magnet.Imax']:g} A",
                          BoundLaw.from_params(params, target=target))))
    plant = Plant.from_params(params)
    out = []
    for name, par, v, s in runs:
        ideal = run_strategy(params, s, target=target, plant=plant)
        b = run_strategy(params, s, bench=True, target=target, plant=plant) if bench else None
        out.append(FrontPoint(name, par, v, ideal, b))
    return out


# -- the whole comparison -----------------------------------------------------


@dataclass(frozen=True)
class StrategyRow:
    """One line of the table: a strategy at its setting."""

    strategy: str
    setting: str
    success: float  # fraction of the Monte Carlo samples meeting the spec
    t_k_median: float  # over all samples, no entry counting as infinite
    t_k_p95: float
    ideal: StrategyRun
    bench: StrategyRun

    def to_dict(self) -> dict:
        def num(x: float):
            return None if not math.isfinite(x) else float(x)

        return {"strategy": self.strategy, "setting": self.setting,
                "success": float(self.success), "t_k_median": num(self.t_k_median),
                "t_k_p95": num(self.t_k_p95), "energy": num(self.bench.energy),
                "peak_current": float(self.bench.peak_current),
                "ideal": self.ideal.to_dict(), "bench": self.bench.to_dict()}


@dataclass(frozen=True)
class StrategyComparison:
    """Result of :func:`compare_strategies` (SI units)."""

    rows: list[StrategyRow]
    monte_carlo: StrategyMonteCarlo
    detuning: DetuningSweep
    front: list[FrontPoint]
    attribution: dict[str, StrategyMonteCarlo]  # "friction", "plant": one cause at a time
    natural_frequency: float
    imax: float
    t_max: float
    frequency_spread: tuple[float, float]  # f_n of the Monte Carlo over the nominal f_n
    settings: dict = field(default_factory=dict)

    def row(self, strategy: str) -> StrategyRow:
        return next(r for r in self.rows if r.strategy == strategy)

    @property
    def bound_is_fastest(self) -> bool:
        """The bound's ``t_k`` is below every other run's, ideal loop (table and front)."""
        bound = self.row("bound").ideal.t_k
        others = [r.ideal.t_k for r in self.rows if r.strategy != "bound" and r.ideal.reached]
        others += [p.ideal.t_k for p in self.front if p.strategy != "bound" and p.ideal.reached]
        return math.isfinite(bound) and all(bound < t for t in others)

    def verdict(self) -> dict:
        """The paper's claim on resonance excitation, in its two parts, against what
        was measured: the frequency knowledge it needs, and the friction it suffers from."""
        res, paper = self.row("resonance"), self.row("paper")
        inside = [r for r in self.detuning.rows() if r["nominal_reached"]]
        lo = min((r["ratio"] for r in inside), default=math.nan)
        hi = max((r["ratio"] for r in inside), default=math.nan)
        causes = {cause: dict(zip(mc.strategies, map(float, mc.success()), strict=True))
                  for cause, mc in self.attribution.items()}

        def worse(cause: str) -> bool | None:
            c = causes.get(cause)
            return None if c is None else c["resonance"] < c["paper"]

        # narrow: the entry band does not cover the spread of f_n the k and m draws give
        f_lo, f_hi = self.frequency_spread
        narrow = not inside or lo > f_lo or hi < f_hi
        plant_worse = worse("plant")
        return {
            "claim": "resonance-based first lift requires good knowledge of the resonance "
                     "frequency and suffers from parameter uncertainties mainly due to the "
                     "friction variations; the energy-based law does not",
            "paper_success": paper.success, "energy_success": self.row("energy").success,
            "resonance_success": res.success, "bound_success": self.row("bound").success,
            "resonance_entry_ratios": [lo, hi] if inside else None,
            "frequency_spread": list(self.frequency_spread),
            "success_by_cause": causes,
            "frequency_claim_holds": bool(narrow and (plant_worse is None or plant_worse)
                                          and res.success < paper.success),
            "friction_claim_holds": worse("friction"),
        }

    def to_dict(self) -> dict:
        mc = self.monte_carlo
        return {
            "natural_frequency": self.natural_frequency, "imax": self.imax, "t_max": self.t_max,
            "energy_kind": ENERGY_KIND, "samples": mc.samples, "seed": mc.seed,
            "monte_carlo_simulator": mc.simulator,
            "rejected": mc.rejected, "settings": self.settings,
            "rows": [r.to_dict() for r in self.rows],
            "bound_is_fastest": self.bound_is_fastest, "verdict": self.verdict(),
            "detuning": {"samples": self.detuning.samples, "rows": self.detuning.rows()},
            "front": [p.to_dict() for p in self.front],
        }

    def plot(self, path=None):
        from ..plotting.strategies import plot_strategies

        return plot_strategies(self, path)


def compare_strategies(params: Params, *, samples: int = 1000, seed: int = 0,
                       detuning_samples: int = 200, ratios: Sequence[float] = DEFAULT_RATIOS,
                       front: Sequence[float] | None = None, target: str | None = None,
                       runner: Runner | None = None,
                       bench_mc: bool = False, **settings) -> StrategyComparison:
    """The whole comparison; ``settings`` go to :func:`default_strategies`
    (``K``, ``force``, ``ratio``, ``duty``, ``phase``); ``bench_mc`` runs the
    table's Monte Carlo on the virtual bench (the detuning and single-cause
    ones stay on the ideal loop)."""
    strategies = default_strategies(params, target=target, **settings)
    mc = strategy_monte_carlo(params, strategies, samples=samples, seed=seed, target=target,
                              runner=runner, bench=bench_mc)
    med, p95 = mc.t_k_quantile(0.5), mc.t_k_quantile(0.95)
    plant = Plant.from_params(params)
    rows = []
    for i, s in enumerate(strategies):
        ideal = run_strategy(params, s, target=target, plant=plant)
        bench = run_strategy(params, s, bench=True, target=target, plant=plant)
        rows.append(StrategyRow(s.name, s.setting, float(mc.success()[i]), float(med[i]),
                                float(p95[i]), ideal, bench))
    res = {k: settings[k] for k in ("force", "duty", "phase") if settings.get(k) is not None}
    det = detuning_sweep(params, ratios, samples=detuning_samples, seed=seed, target=target,
                         runner=runner, **res)
    fr = time_energy_front(params, front, target=target)
    attribution = {}
    if detuning_samples > 0:
        for cause in ("friction", "plant"):
            attribution[cause] = strategy_monte_carlo(
                params, strategies, samples=detuning_samples, seed=seed, target=target,
                runner=runner, only=cause)
    return StrategyComparison(rows, mc, det, fr, attribution, natural_frequency(params),
                              params["magnet.Imax"], params["target.t_max"],
                              frequency_spread(params),
                              settings={"samples": samples, "seed": seed, "bench_mc": bench_mc,
                                        "detuning_samples": detuning_samples, **settings})
