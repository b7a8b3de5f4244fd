"""Everything the return map says at one current limit: the continued branch of
cycles, the landmarks, the regions, the separatrix, the describing-function
estimate and the equilibrium sets (checked by simulation)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import EmvaInputError
from ..params import Params
from ..target import TargetRegion
from ._model import with_imax
from .continuation import ContinuationOptions, CycleBranch, continue_cycles
from .cycles import Cycle, CycleNotFound, find_cycle
from .describing import DescribingFunctionEstimate, describing_function_estimate
from .equilibria import EquilibriumSet, check_equilibrium_set, equilibrium_set
from .landmarks import (
    Landmark,
    Region,
    locate_fold,
    locate_grazing,
    locate_hopf,
    locate_sliding,
    locate_target_entry,
)
from .returnmap import ReturnMap
from .scenario import Scenario, read_branch, regions_from
from .separatrix import Separatrix, separatrix

__all__ = ["OrbitAnalysis", "OrbitOptions", "analyse_orbits"]


@dataclass(frozen=True)
class OrbitOptions:
    """Settings of :func:`analyse_orbits` (gains in N)."""

    kmin: float = 0.0
    kmax: float = 30.0
    tol: float = 1e-5
    continuation: ContinuationOptions = field(default_factory=ContinuationOptions)
    separatrix_points: int = 60
    describing_points: int = 40
    equilibrium_dk: float = 0.05
    equilibrium_checks: int = 6
    saturate: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.kmin) and math.isfinite(self.kmax)
                and 0 <= self.kmin < self.kmax):
            raise EmvaInputError(f"gain range [{self.kmin:g}, {self.kmax:g}] N: expected "
                                 f"0 <= kmin < kmax")
        if not self.tol > 0:
            raise EmvaInputError(f"landmark tolerance {self.tol:g} N: expected > 0")


@dataclass(frozen=True)
class OrbitAnalysis:
    """Return-map results at one current limit ``imax`` (A)."""

    imax: float
    params: Params
    branch: CycleBranch | None
    landmarks: dict[str, Landmark]
    regions: tuple[Region, ...]
    separatrix: Separatrix | None
    describing: DescribingFunctionEstimate
    equilibria: tuple[EquilibriumSet, ...]
    equilibrium_checks: dict
    options: OrbitOptions
    scenario: Scenario | None = None

    def stable_cycles(self, K: float) -> list[Cycle]:
        if self.branch is None:
            return []
        rmap = ReturnMap(self.params, 1, self.options.saturate)
        return [c for c in self.branch.cycles_at(rmap, K) if c.stable]

    def plot(self, path=None):
        """The diagram without brute-force points."""
        from .study import BifurcationDiagram

        return BifurcationDiagram(self, (), None).plot(path)

    def to_dict(self) -> dict:
        return {
            "imax": self.imax,
            "landmarks": {k: v.to_dict() for k, v in self.landmarks.items()},
            "regions": [r.to_dict() for r in self.regions],
            "scenario": self.scenario.to_dict() if self.scenario else None,
            "describing_function": self.describing.fold_landmark(),
            "branch": {"points": len(self.branch) if self.branch else 0,
                       "ends": [e.__dict__ for e in self.branch.ends] if self.branch else [],
                       "evaluations": self.branch.evaluations if self.branch else 0},
            "equilibrium_checks": self.equilibrium_checks,
        }


def _start_cycle(rmap: ReturnMap, K: float, x_guess: float) -> Cycle:
    """Iterate the map into the stable cycle's basin, then Newton."""
    x = x_guess
    x0, x_max = rmap.x0, rmap.params["plant.x_max"]
    for _ in range(400):
        pt = rmap.evaluate(x, K)
        if pt.half.kind == "impact" or pt.full.kind == "impact":
            x = x0 + 0.9 * (x - x0)
            continue
        if not pt.defined:
            x = 0.5 * (x + x_max)
            continue
        if abs(pt.x - x) < 1e-8:
            break
        x = pt.x
    return find_cycle(rmap, K, x)


#: smallest amplitude (m) taken for a cycle when looking for a start
_MIN_AMPLITUDE = 1e-7


def _start_gains(opts: OrbitOptions, fs: float, describing: DescribingFunctionEstimate,
                 grazing: float | None) -> list[float]:
    """Gains to look for a stable cycle at: the Hopf gain first (the paper's middle of
    region II-III), just below the grazing (where the stable cycle touches a stop,
    however narrow its range), where the describing function sees one, then a
    coarse grid (the estimate ignores the stops and the set)."""
    span = opts.kmax - opts.kmin
    cands = [min(max(fs, opts.kmin), opts.kmax), min(max(fs, opts.kmin) + 0.1 * span,
                                                     opts.kmax)]
    if grazing is not None and grazing > opts.kmin:
        cands += [max(opts.kmin, grazing - f * span) for f in (0.002, 0.01)]
    stable = sorted({round(c.K, 9) for c in describing.cycles if c.stable})
    cands += stable[len(stable) // 2:len(stable) // 2 + 1]
    cands += [opts.kmin + span * f for f in (0.5, 0.75, 0.25, 0.9, 0.1, 1.0)]
    out: list[float] = []
    for K in cands:
        if all(abs(K - k) > 1e-3 * span for k in out):
            out.append(float(K))
    return out


def _find_branch(maps, opts: OrbitOptions, describing: DescribingFunctionEstimate,
                 grazing: Landmark) -> CycleBranch | None:
    params = maps[0].params
    cont = replace(opts.continuation, k_range=(opts.kmin, opts.kmax))
    fallback: Cycle | None = None
    for K in _start_gains(opts, params["friction.Fs"], describing, grazing.K):
        near = [c for c in describing.cycles if c.stable]
        X = (min(near, key=lambda c: abs(c.K - K)).X if near
             else 0.5 * (params["plant.x_max"] - params.x0))
        x_guess = min(params.x0 + X, params["plant.x_max"] - 1e-6)
        try:
            cyc = _start_cycle(maps[0], K, x_guess)
        except CycleNotFound:
            continue
        if abs(cyc.x - params.x0) < _MIN_AMPLITUDE:
            continue  # the point x0 itself (no friction at K = 0), not a cycle
        if cyc.stable:
            return continue_cycles(maps[0], cyc, cont)
        fallback = fallback or cyc
    if fallback is not None:
        try:
            return continue_cycles(maps[0], fallback, cont)
        except CycleNotFound:
            return None
    return None


def _landmarks(params: Params, maps, branch: CycleBranch | None, opts: OrbitOptions,
               grazing: Landmark) -> tuple[dict[str, Landmark], Scenario]:
    """Locate every landmark the branch and the equilibrium sets call for."""
    tol, sat = opts.tol, opts.saturate
    reading = read_branch(branch)
    lm: dict[str, Landmark] = {}
    if branch is not None and branch.folds:
        lm["fold"] = locate_fold(maps[0], branch, tol=tol)
    else:
        why = ("no branch of cycles" if branch is None else
               "no sign change of dK/ds along the continued branch of cycles")
        lm["fold"] = Landmark.not_found("fold", "saddle-node of cycles", why)
    lm["hopf"] = locate_hopf(params, kmax=opts.kmax, tol=tol, saturate=sat)
    hopf_K = lm["hopf"].K
    k_top = min(hopf_K, opts.kmax) if hopf_K is not None else opts.kmax
    if reading.birth == "fold" and reading.beyond_fold == "edge" and lm["fold"].K is not None:
        lm["sliding"] = locate_sliding(maps, lm["fold"].interval[1], k_top - 1e-9, tol=tol,
                                       fold=lm["fold"])
    elif reading.birth == "edge":
        lo = max(opts.kmin, reading.birth_K - 1.0)
        lm["sliding"] = locate_sliding(maps, lo, min(k_top - 1e-9, reading.death_K), tol=tol,
                                       stable=True)
    else:
        why = ("no stable cycle" if not reading.stable_cycle else
               f"the stable cycle is born {reading.birth!r}, and no unstable cycle runs into "
               "the equilibrium set")
        lm["sliding"] = Landmark.not_found(
            "sliding", "a cycle meets the equilibrium set (sliding bifurcation)", why)
    lm["grazing"] = grazing
    birth_name = {"fold": "fold", "edge": "sliding", "x0": "hopf"}.get(reading.birth)
    if birth_name is not None and lm[birth_name].K is None:
        birth_name = None
    death_name = "grazing" if reading.death == "stop" and lm["grazing"].K is not None else None
    if reading.stable_cycle:
        k_birth = (lm[birth_name].K if birth_name else
                   opts.kmin if reading.birth == "range" else reading.birth_K)
        k_end = opts.kmax if reading.death == "range" else reading.death_K
        if lm["grazing"].K is not None:
            k_end = min(k_end, lm["grazing"].K)
        lm["target_entry"] = locate_target_entry(maps, TargetRegion.from_params(params),
                                                 k_birth, k_end, tol=tol)
    else:
        lm["target_entry"] = Landmark.not_found(
            "target_entry", "stable cycle enters the target region",
            "no stable non-impacting cycle: the target is reached only through impacts")
    scenario = Scenario(reading, birth_name, death_name,
                        "hopf" if hopf_K is not None else None,
                        "grazing" if lm["grazing"].K is not None else None)
    return lm, scenario


def analyse_orbits(params: Params, options: OrbitOptions | None = None,
                   imax: float | None = None) -> OrbitAnalysis:
    """Continue the cycles, read the scenario and locate every landmark at one
    current limit."""
    opts = options or OrbitOptions()
    params = with_imax(params, imax)
    sat = opts.saturate
    maps = (ReturnMap(params, 1, sat), ReturnMap(params, -1, sat))
    describing = describing_function_estimate(
        params, np.linspace(max(opts.kmin, 0.0), opts.kmax, opts.describing_points))
    grazing = locate_grazing(maps, opts.kmin, opts.kmax, tol=opts.tol)
    branch = _find_branch(maps, opts, describing, grazing)
    lm, scenario = _landmarks(params, maps, branch, opts, grazing)
    regions = regions_from(lm, scenario, opts.kmin, opts.kmax)
    sep = (separatrix(maps[0], branch, lm["fold"], lm["sliding"], lm["hopf"],
                      points=opts.separatrix_points) if branch is not None else None)
    n_eq = int(math.floor((opts.kmax - opts.kmin) / opts.equilibrium_dk + 1e-9)) + 1
    gains = opts.kmin + opts.equilibrium_dk * np.arange(n_eq)
    plant = maps[0].plant
    equilibria = tuple(equilibrium_set(params, float(K), plant=plant, saturate=sat)
                       for K in gains)
    checks = [check_equilibrium_set(params, equilibria[i], saturate=sat)
              for i in np.linspace(0, n_eq - 1, opts.equilibrium_checks).astype(int)]
    eq_checks = {"gains": [c.K for c in checks], "agree": sum(c.agrees for c in checks),
                 "checked": len(checks),
                 "method": "rest starts 1e-9 m inside each edge stay, 1e-9 m outside slip"}
    return OrbitAnalysis(params["magnet.Imax"], params, branch, lm, regions, sep, describing,
                         equilibria, eq_checks, opts, scenario)
