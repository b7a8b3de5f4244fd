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
    regions_from,
)
from .returnmap import ReturnMap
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


def analyse_orbits(params: Params, options: OrbitOptions | None = None,
                   imax: float | None = None) -> OrbitAnalysis:
    """Continue the cycles and locate every landmark at one current limit."""
    opts = options or OrbitOptions()
    params = with_imax(params, imax)
    sat = opts.saturate
    maps = (ReturnMap(params, 1, sat), ReturnMap(params, -1, sat))
    fs = params["friction.Fs"]
    describing = describing_function_estimate(
        params, np.linspace(max(opts.kmin, 0.0), opts.kmax, opts.describing_points))
    cont = replace(opts.continuation, k_range=(opts.kmin, opts.kmax))
    k_start = min(max(fs, opts.kmin), opts.kmax)
    stable_df = [c for c in describing.cycles if c.stable]
    X = (min(stable_df, key=lambda c: abs(c.K - k_start)).X if stable_df
         else 0.5 * (params["plant.x_max"] - params.x0))
    x_guess = min(params.x0 + X, params["plant.x_max"] - 1e-6)
    try:
        branch: CycleBranch | None = continue_cycles(maps[0], _start_cycle(maps[0], k_start,
                                                                           x_guess), cont)
    except CycleNotFound:
        branch = None
    tol = opts.tol
    lm: dict[str, Landmark] = {}
    lm["fold"] = (locate_fold(maps[0], branch, tol=tol) if branch is not None else
                  Landmark.not_found("fold", "saddle-node of cycles", "no branch of cycles"))
    lm["hopf"] = locate_hopf(params, kmax=opts.kmax, tol=tol, saturate=sat)
    lm["sliding"] = locate_sliding(maps, lm["fold"], lm["hopf"], tol=tol)
    k_lo = lm["fold"].K if lm["fold"].K is not None else opts.kmin
    lm["grazing"] = locate_grazing(maps, k_lo, opts.kmax, tol=tol)
    lm["target_entry"] = locate_target_entry(maps, TargetRegion.from_params(params), k_lo,
                                             opts.kmax, tol=tol)
    regions = regions_from(lm, opts.kmin, opts.kmax)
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
                         equilibria, eq_checks, opts)
