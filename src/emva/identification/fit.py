"""Two-stage identification (§III-E): genetic algorithm, then Levenberg-Marquardt.

:func:`identify` fits the chosen parameters of a base set to a free-response
record, an onset record, or both jointly (their costs add up: the same
sensor, the same weight per second of data). Stage 1 is a genetic algorithm
(``pygad``) over the search box; its initial population contains the base
set itself, so a base set that already fits is kept. Stage 2 is
``scipy.optimize.least_squares(method="lm")`` on the position residuals,
together with the start position of each run (a nuisance with the prior of
its pre-trigger mean; see :class:`~.problem.Problem`).
Then come the linearised statistics and the profiles of ``J``
(:mod:`.uncertainty`) and the identifiability warnings.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pygad
from scipy.optimize import least_squares

from ..errors import DataFileError, EmvaInputError
from ..params import Params
from ..runner import Runner
from .data import FreeRecord, OnsetRecord
from .model import FreeExperiment, OnsetExperiment
from .problem import DEFAULT_FIT, START_UNIT, Evaluator, FitSpace, Problem, short
from .result import FittedParameter, Identification, StageReport
from .uncertainty import Linearised, Profile, jacobian, linearised, profiles

__all__ = ["GAOptions", "FitOptions", "identify"]


@dataclass(frozen=True)
class GAOptions:
    """Genetic-algorithm stage: population size, generations, parents mating."""

    population: int = 32
    generations: int = 25
    parents: int = 10
    mutation_probability: float = 0.25
    elitism: int = 2

    def __post_init__(self) -> None:
        if self.population < 4 or self.generations < 1:
            raise EmvaInputError("GA: expected a population of at least 4 and at least one "
                                 "generation")
        if not 2 <= self.parents <= self.population:
            raise EmvaInputError(f"GA parents = {self.parents}: expected 2 to the population")


@dataclass(frozen=True)
class FitOptions:
    """Everything :func:`identify` can be told besides the data.

    ``diff_step`` and ``stats_step``: finite-difference steps in ``z`` of the
    local stage (large enough to see past the small-scale roughness that
    near-threshold onset runs give the cost) and of the final statistics;
    ``bounds``: search range ``base * [1 - bounds, 1 + bounds]``; ``ga``:
    the global stage (``None`` skips it: the local stage starts from the
    base set);
    ``profile_points``: grid of each profile (0 skips the profiles);
    ``rel_tol``: a parameter whose relative standard error exceeds it is
    flagged poorly determined; ``corr_tol``: correlations beyond it are
    reported; ``noise_floor`` (m): the statistics never assume a sensor
    noise below it (noise-free synthetic data would otherwise make every
    parameter look exactly determined).
    """

    bounds: float = 0.5
    ga: GAOptions | None = field(default_factory=GAOptions)
    lm_max_nfev: int = 200
    diff_step: float = 1e-3
    stats_step: float = 1e-4
    profile_points: int = 9
    profile_max_nfev: int = 40
    rel_tol: float = 0.1
    corr_tol: float = 0.95
    noise_floor: float = 1e-6


def _experiments(free: FreeRecord | None, onset: OnsetRecord | None, base: Params
                 ) -> tuple[FreeExperiment | OnsetExperiment, ...]:
    exps: list[FreeExperiment | OnsetExperiment] = []
    lo, hi = base["plant.x_min"], base["plant.x_max"]
    margin = 0.2 * (hi - lo)
    for rec in (free, onset):
        if rec is None:
            continue
        xs = rec.x if isinstance(rec, FreeRecord) else np.concatenate(
            [r.x for r in rec.runs])
        if xs.min() < lo - margin or xs.max() > hi + margin:
            raise DataFileError(
                f"{rec.source}: positions {xs.min():g} to {xs.max():g} m lie outside the "
                f"stroke [{lo:g}, {hi:g}] m of the base set (x is the gap to the upper core, "
                f"in metres)")
        exps.append(FreeExperiment(rec) if isinstance(rec, FreeRecord) else
                    OnsetExperiment(rec))
    if not exps:
        raise EmvaInputError("identify: give a free-response record, an onset record or both")
    return tuple(exps)


def _ga_stage(ev: Evaluator, opts: GAOptions, seed: int | None,
              starts: Sequence[np.ndarray] = ()) -> tuple[np.ndarray, float]:
    """Best point of a GA whose first individuals are the base set and ``starts``."""
    space = ev.problem.space
    rng = np.random.default_rng(seed)
    init = rng.uniform(space.lower, space.upper, (opts.population, space.size))
    init[0] = 0.0  # the base set itself
    for k, z in enumerate(starts[: opts.population - 1]):
        init[k + 1] = np.clip(z, space.lower, space.upper)
    best: dict[str, object] = {"J": math.inf, "z": init[0]}

    def fitness(_ga: pygad.GA, solutions: np.ndarray, _idx: object) -> list[float]:
        Z = np.atleast_2d(np.asarray(solutions, dtype=float))
        J = ev.costs(Z, stage="genetic algorithm")
        k = int(np.argmin(J))
        if J[k] < best["J"]:  # type: ignore[operator]
            best["J"], best["z"] = float(J[k]), Z[k].copy()
        return (-np.log(np.maximum(J, 1e-300))).tolist()

    ga = pygad.GA(
        num_generations=opts.generations, num_parents_mating=opts.parents,
        fitness_func=fitness, fitness_batch_size=opts.population,
        initial_population=init, gene_type=float,
        gene_space=[{"low": float(lo), "high": float(hi)}
                    for lo, hi in zip(space.lower, space.upper, strict=True)],
        parent_selection_type="tournament", K_tournament=3, crossover_type="scattered",
        mutation_type="random", mutation_by_replacement=True,
        mutation_probability=opts.mutation_probability, keep_elitism=opts.elitism,
        random_seed=seed, suppress_warnings=True,
        on_generation=lambda _ga: generations.advance())
    # the stage counts generations; the batches of each run inside it
    with ev.runner.progress.stage("genetic algorithm", opts.generations,
                                  "generation") as generations:
        ga.run()
    return np.asarray(best["z"], dtype=float), float(best["J"])  # type: ignore[arg-type]


def _bracket_starts(space: FitSpace, bracket: tuple[float, float], z0: np.ndarray
                    ) -> list[np.ndarray]:
    """Starting points with ``Fs`` inside the onset bracket: the threshold
    makes ``J`` step along ``Fs``, and a start outside the bracket falls into
    a local minimum where a start position absorbs the difference. ``vs`` is
    spread over its range (the free response does not fix it)."""
    if "friction.Fs" not in space.names:
        return []
    i = space.names.index("friction.Fs")
    lo, hi = bracket
    lo_v, hi_v = space.base[i] * np.exp([space.lower[i], space.upper[i]])
    lo, hi = max(lo, lo_v), min(hi, hi_v)
    if not lo < hi:
        return []
    out = []
    j = space.names.index("friction.vs") if "friction.vs" in space.names else None
    for f in (0.5,) if j is None else (0.5, 0.25, 0.75):
        z = z0.copy()
        z[i] = math.log(0.5 * (lo + hi) / space.base[i])
        if j is not None:
            z[j] = space.lower[j] + f * (space.upper[j] - space.lower[j]) if f != 0.5 else z0[j]
        out.append(z)
    return out


def _lm_stage(ev: Evaluator, z0: np.ndarray, opts: FitOptions
              ) -> tuple[np.ndarray, np.ndarray, object]:
    """Levenberg-Marquardt in ``(y, u)``: ``z = mid + half sin(y)`` and the
    start shifts ``u``; the Jacobian is :func:`.uncertainty.jacobian`."""
    space = ev.problem.space
    p = space.size
    half = 0.5 * (space.upper - space.lower)

    def fun(yu: np.ndarray) -> np.ndarray:
        return ev.residuals(space.from_unbounded(yu[:p]), yu[p:])

    def jac(yu: np.ndarray) -> np.ndarray:
        G = jacobian(ev, space.from_unbounded(yu[:p]), yu[p:], step=opts.diff_step,
                     step_u=0.05)
        G[:, :p] *= half * np.cos(yu[:p])
        return G

    yu0 = np.r_[space.to_unbounded(z0), np.zeros(ev.problem.n_starts)]
    sol = least_squares(fun, yu0, jac=jac, method="lm", max_nfev=opts.lm_max_nfev,
                        xtol=1e-10, ftol=1e-12, gtol=1e-12)
    return space.from_unbounded(sol.x[:p]), sol.x[p:], sol


def identify(
    free: FreeRecord | None,
    base: Params,
    fit: Sequence[str] = DEFAULT_FIT,
    *,
    onset: OnsetRecord | None = None,
    options: FitOptions | None = None,
    seed: int | None = 0,
    runner: Runner | None = None,
) -> Identification:
    """Fit ``fit`` (short names such as ``"Fc"`` or dotted names) of ``base``
    to the records; returns an :class:`~.result.Identification`.

    The model runs of the genetic algorithm, the Jacobian and the profiles
    are tasks of ``runner`` (default: here); the result does not depend on it.
    """
    opts = options or FitOptions()
    started = time.perf_counter()
    space = FitSpace.around(base, fit, opts.bounds)
    problem = Problem(base, space, _experiments(free, onset, base))
    z_base = np.zeros(space.size)
    stages: list[StageReport] = []
    prior_runs, starts = 0, []
    if free is not None and onset is not None:
        # the free response alone first: its optimum seeds the joint search, whose
        # cost (dominated by the onset runs) has local minima trading Fc, b for Fs, vs
        alone = identify(free, base, fit, options=replace(opts, profile_points=0), seed=seed,
                         runner=runner)
        starts.append(space.z_of([alone.fitted[short(n)].value for n in space.names]))
        prior_runs = alone.model_runs
        stages.append(StageReport("free response alone", alone.J, alone.model_runs,
                                  alone.elapsed, "seeds the joint fit"))
    bracket = OnsetExperiment(onset).bracket(base) if onset is not None else None
    if bracket is not None:
        starts.extend(_bracket_starts(space, bracket,
                                      starts[0] if starts else np.zeros(space.size)))
    with Evaluator(problem, runner) as ev:
        ev.extra_runs += prior_runs
        J_base = problem.data_cost(ev.residuals(z_base))
        z_start, J_start = z_base, J_base
        for z in starts:
            J = problem.data_cost(ev.residuals(z))
            if J < J_start:
                z_start, J_start = z, J
        if opts.ga is not None:
            t0, n0 = time.perf_counter(), ev.model_runs
            z_start, J_start = _ga_stage(ev, opts.ga, seed, starts)
            stages.append(StageReport("genetic algorithm", J_start, ev.model_runs - n0,
                                      time.perf_counter() - t0, "best of the population"))
        t0, n0 = time.perf_counter(), ev.model_runs
        with ev.runner.progress.stage("local fit", 1, "fit") as local:
            z_hat, u_hat, sol = _lm_stage(ev, z_start, opts)
            local.advance()
        if 2 * sol.cost > J_start:  # never worse than where the local stage started
            z_hat, u_hat = z_start, np.zeros(problem.n_starts)
        r_hat = ev.residuals(z_hat, u_hat)
        J_hat = problem.data_cost(r_hat)
        stages.append(StageReport("Levenberg-Marquardt", J_hat, ev.model_runs - n0,
                                  time.perf_counter() - t0, sol.message))
        t0, n0 = time.perf_counter(), ev.model_runs
        G = jacobian(ev, z_hat, u_hat, step=opts.stats_step, step_u=0.01)
        values = space.values(z_hat)
        w = problem.mean_weight
        dof = max(problem.n_residuals - space.size, 1)
        s2 = max(J_hat / dof, opts.noise_floor ** 2 * w)
        lin = linearised(G, s2, values)
        profs = (profiles(ev, z_hat, u_hat, J_hat, s2, opts.profile_points,
                          opts.profile_max_nfev) if opts.profile_points >= 3 else [])
        stages.append(StageReport("uncertainty", J_hat, ev.model_runs - n0,
                                  time.perf_counter() - t0,
                                  f"Jacobian and {len(profs)} profile(s)"))
        model_runs = ev.model_runs
    fitted, warnings = _assess(problem, z_hat, values, lin, profs, opts)
    if not sol.success:
        warnings.append(f"Levenberg-Marquardt stopped without converging: {sol.message}")
    lower_J = [p for p in profs if p.J_min < J_hat * (1 - 1e-6) - 1e-30]
    if lower_J:
        warnings.append("a profile found a lower cost than the fit (along "
                        + ", ".join(short(p.name) for p in lower_J)
                        + "): the fit is a local minimum; widen the search or enlarge the GA")
    fitted_params = problem.params_at(z_hat)
    if bracket is not None and not bracket[0] <= fitted_params["friction.Fs"] <= bracket[1]:
        warnings.append(f"Fs = {fitted_params['friction.Fs']:.4g} N lies outside the bracket "
                        f"[{bracket[0]:.4g}, {bracket[1]:.4g}] N that the onset outcomes give "
                        f"by the sticking rule alone: check the gains and the base set's k, xM")
    return Identification(
        base=base, params=fitted_params, fitted=fitted, names=space.names,
        correlation=lin.correlation, J=J_hat, J_base=J_base, n_samples=problem.n_residuals,
        noise_std=math.sqrt(J_hat / dof / w), model_runs=model_runs,
        start_shifts=u_hat * START_UNIT, onset_bracket=bracket,
        elapsed=time.perf_counter() - started, stages=tuple(stages), profiles=tuple(profs),
        warnings=tuple(warnings), free=free, onset=onset)


def _assess(problem: Problem, z_hat: np.ndarray, values: np.ndarray, lin: Linearised,
            profs: Sequence[Profile], opts: FitOptions
            ) -> tuple[dict[str, FittedParameter], list[str]]:
    """Fitted values with their intervals and flags, and the warnings."""
    space = problem.space
    by_name = {p.name: p for p in profs}
    fitted: dict[str, FittedParameter] = {}
    warnings: list[str] = []
    at_bound = set(space.at_bound(z_hat))
    for i, name in enumerate(space.names):
        prof = by_name.get(name)
        se, rel = float(lin.stderr[i]), float(lin.rel_stderr[i])
        ci = ((float(values[i] * math.exp(-1.96 * rel)), float(values[i] * math.exp(1.96 * rel)))
              if math.isfinite(rel) else (0.0, math.inf))
        if prof is not None:  # the profile widens the interval where J is not quadratic
            ci = (min(ci[0], prof.interval[0]), max(ci[1], prof.interval[1]))
        reasons = []
        if not rel <= opts.rel_tol:
            reasons.append("relative standard error "
                           + (f"{100 * rel:.0f} %" if math.isfinite(rel) else "infinite"))
        if prof is not None and not prof.bounded:
            lo, hi = space.base[i] * np.exp([space.lower[i], space.upper[i]])
            reasons.append(f"the profile of J stays within its 95 % threshold up to the end of "
                           f"the search range [{lo:.4g}, {hi:.4g}]")
        if name in at_bound:
            reasons.append("the fit ended on the search bound")
        determined = not reasons
        if not determined:
            hint = (" Add onset-test data (emva synth --kind onset, emva identify --onset) to "
                    "determine static friction." if short(name) in ("Fs", "vs") else "")
            warnings.append(f"{short(name)} = {values[i]:.4g} is poorly determined by these "
                            f"data: {'; '.join(reasons)}.{hint}")
        fitted[short(name)] = FittedParameter(
            name=name, value=float(values[i]), stderr=se, rel_stderr=rel, interval=ci,
            determined=determined, start=float(space.base[i]))
    C = lin.correlation
    for i in range(space.size):
        for j in range(i + 1, space.size):
            if abs(C[i, j]) > opts.corr_tol:
                warnings.append(f"{short(space.names[i])} and {short(space.names[j])} are "
                                f"strongly correlated ({C[i, j]:+.3f}): the data determine a "
                                f"combination of them better than either")
    return fitted, warnings
