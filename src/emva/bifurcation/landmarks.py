"""Located bifurcation points, each with its bracketing interval and method.

* ``fold`` -- saddle-node of cycles: the least ``K`` with a fixed point of the
  return map. Bracketed by the continuation (sign change of ``dK/ds``), then
  bisected on the sign of ``max_x [P(x; K) - x]`` (bounded Brent maximisation
  over ``x``): below it every orbit on the section loses amplitude, above it
  one gains.
* ``sliding`` -- the unstable cycle born at the fold runs into the equilibrium
  set (a sliding bifurcation; the describing function cannot see it): bisected
  on the sign of ``P(edge+) - edge`` for orbits released just outside either
  edge of the rest set (an orbit that sticks counts as decaying).
* ``hopf`` -- the equilibrium set collapses to ``x0`` (subcritical Hopf of the
  paper): closed form ``K = Fs`` while the bounds at ``x0`` exceed ``Fs``,
  checked by bisection on ``K`` of "a rest at ``x0 + delta`` slips" with the
  simulator (threshold ``Fs - k delta``; the interval is widened by ``k delta``).
* ``grazing`` -- the stable cycle touches a stop at zero velocity: bisected on
  the sign of ``P(stop) - stop`` for the orbit released at rest on the stop
  (an impact counts as growth), on both stops; the lower gain wins.
* ``target_entry`` -- least ``K`` whose stable cycle enters the target
  ellipse; it first does so at its turning point, ``x = xc -+ rx`` at ``v = 0``
  (the orbit's curvature there is opposite to the ellipse's): bisected like
  the grazing, at that threshold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from scipy.optimize import minimize_scalar

from ..params import Params
from ..simulate import Plant, SimulationOptions, simulate
from ..target import TargetRegion
from ._model import gain_law
from ._numerics import Bracket, bisect_predicate
from .continuation import CycleBranch
from .equilibria import equilibrium_set
from .returnmap import ReturnMap

__all__ = ["Landmark", "Region", "locate_fold", "locate_grazing", "locate_hopf",
           "locate_sliding", "locate_target_entry"]


@dataclass(frozen=True)
class Landmark:
    """A located special point: ``K`` (N) inside ``interval``, found by ``method``.

    ``kind`` names the bifurcation; ``x`` is the state on the section there
    (when meaningful); ``converged`` is false when the point was not found or
    the bracket did not reach the tolerance (then ``K`` may be ``None``).
    """

    name: str
    kind: str
    K: float | None
    interval: tuple[float, float] | None
    method: str
    converged: bool
    x: float | None = None
    evaluations: int = 0
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        out = {"K": self.K, "interval": list(self.interval) if self.interval else None,
               "method": self.method, "type": self.kind, "converged": self.converged}
        if self.x is not None:
            out["x"] = self.x
        if self.K is None:
            out["absent"] = self.method
        out.update(self.details)
        return out

    @classmethod
    def not_found(cls, name: str, kind: str, method: str) -> Landmark:
        return cls(name, kind, None, None, method, False)


def _from_bracket(name: str, kind: str, br: Bracket, method: str, x: float | None = None,
                  **details) -> Landmark:
    return Landmark(name, kind, br.mid, (br.lo, br.hi), method, br.converged, x,
                    br.evaluations, dict(details))


# -- fold -------------------------------------------------------------------------
def _max_gain(rmap: ReturnMap, K: float, x_lo: float, x_hi: float) -> tuple[float, float]:
    """``max_x side*(P(x) - x)`` on ``[x_lo, x_hi]`` (undefined points count as -1 m)."""
    def neg(x: float) -> float:
        p = rmap(x, K)
        return 1.0 if math.isnan(p) else -rmap.side * (p - x)

    res = minimize_scalar(neg, bounds=(x_lo, x_hi), method="bounded",
                          options={"xatol": 1e-11})
    return -float(res.fun), float(res.x)


def locate_fold(rmap: ReturnMap, branch: CycleBranch, *, tol: float = 1e-5) -> Landmark:
    name, kind = "fold", "saddle-node of cycles"
    if not branch.folds:
        return Landmark.not_found(name, kind, "no sign change of dK/ds along the continued "
                                  "branch of cycles")
    i = min(branch.folds, key=lambda j: min(branch.K[j], branch.K[j + 1]))
    k_top = float(min(branch.K[i], branch.K[i + 1]))
    xs = sorted((float(branch.x[i]), float(branch.x[i + 1])))
    pad = max(xs[1] - xs[0], 2e-7)
    x_lo, x_hi = xs[0] - 2 * pad, xs[1] + 2 * pad
    where = {"x": 0.5 * (xs[0] + xs[1])}

    def exists(K: float) -> bool:
        best, x_best = _max_gain(rmap, K, x_lo, x_hi)
        if best > 0.0:
            where["x"] = x_best
        return best > 0.0

    k_low = k_top - 0.01
    while exists(k_low):
        k_low -= 2 * (k_top - k_low)
        if k_low < 0:
            return Landmark.not_found(name, kind, "cycles persist down to K = 0")
    br = bisect_predicate(exists, k_low, k_top, tol=tol, check_ends=False)
    method = ("pseudo-arclength continuation of P(x)-x = 0 on (x, K) (sign change of dK/ds), "
              "refined by bisection on the sign of max_x [P(x;K) - x] (bounded Brent "
              "maximisation over x): no cycle at the lower end, two at the upper")
    lin = rmap.linearize(where["x"], br.hi)
    return _from_bracket(name, kind, br, method, where["x"], multiplier=lin.P_x)


# -- sliding (the unstable cycle hits the equilibrium set) ---------------------------
def _edge_grows(maps: tuple[ReturnMap, ReturnMap], K: float, eps: float) -> bool:
    eq = equilibrium_set(maps[0].params, K, plant=maps[0].plant, saturate=maps[0].saturate)
    if not eq.stable:
        return True
    for rmap in maps:
        edge = eq.hi if rmap.side > 0 else eq.lo
        x = edge + rmap.side * eps
        p = rmap(x, K)
        if not math.isnan(p) and rmap.side * (p - x) > 0.0:
            return True
    return False


def locate_sliding(maps: tuple[ReturnMap, ReturnMap], lo: float, hi: float, *,
                   tol: float = 1e-5, eps: float = 1e-10, stable: bool = False,
                   fold: Landmark | None = None) -> Landmark:
    """Where a cycle meets the equilibrium set, bisected on ``[lo, hi]``.

    ``stable=False``: the unstable cycle past the fold slides into the set
    (the paper's scenario); ``stable=True``: the stable cycle itself is born
    on the edge of the set (no fold). Either way below the point orbits
    released just outside the set decay, above it they grow.
    """
    name = "sliding"
    kind = ("stable cycle born on the edge of the equilibrium set (sliding bifurcation)"
            if stable else "unstable cycle meets the equilibrium set (sliding bifurcation)")
    method = ("bisection on the sign of P(edge + 1e-10 m) - edge for orbits released just "
              "outside either edge of the equilibrium set (sticking counts as decay): below, "
              + ("orbits next to the set stick; above, they grow into the stable cycle" if stable
                 else "the unstable cycle separates the basins; above, the edge of the set does"))
    if not lo < hi:
        return Landmark.not_found(name, kind, f"empty gain interval [{lo:g}, {hi:g}] N")
    if _edge_grows(maps, lo, eps):
        if fold is not None and fold.K is not None:
            return Landmark(name, kind, fold.K, fold.interval, method + "; already past it at "
                            "the fold", True)
        return Landmark.not_found(name, kind, method + f": orbits next to the set already grow "
                                  f"at K = {lo:g} N")
    if not _edge_grows(maps, hi, eps):
        return Landmark.not_found(name, kind, method + f": orbits next to the set decay up to "
                                  f"K = {hi:g} N")
    br = bisect_predicate(lambda K: _edge_grows(maps, K, eps), lo, hi, tol=tol,
                          check_ends=False)
    eq = equilibrium_set(maps[0].params, br.mid, plant=maps[0].plant)
    details = {"after_fold": br.mid - fold.K} if fold is not None and fold.K is not None else {}
    return _from_bracket(name, kind, br, method, eq.hi if eq.stable else None, **details)


# -- Hopf (collapse of the equilibrium set) --------------------------------------------
def locate_hopf(params: Params, *, kmax: float = 30.0, tol: float = 1e-5,
                delta: float = 1e-12, saturate: bool = True) -> Landmark:
    name, kind = "hopf", "subcritical Hopf (equilibrium set collapses to x0)"
    plant = Plant.from_params(params)
    fs, k, x0 = params["friction.Fs"], params["plant.k"], params.x0
    lower, upper = plant.force_bounds(x0)
    reach = min(float(upper), -float(lower)) if saturate else math.inf
    opts = SimulationOptions(max_events=64)

    def slips(K: float) -> bool:
        traj = simulate(params, gain_law(K, saturate), x_init=x0 + delta, t_end=1e-3,
                        plant=plant, options=opts)
        return traj.final["x"] != x0 + delta or traj.status != "rest"

    if reach <= fs or not slips(kmax):
        return Landmark.not_found(name, kind, f"the coils cannot exceed Fs at x0 "
                                  f"(bound {reach:.4g} N): the equilibrium set never collapses")
    br = bisect_predicate(slips, 0.0, kmax, tol=tol, check_ends=False)
    method = ("closed form K = Fs (half-width (Fs - K)/k of the equilibrium set vanishes); "
              f"checked by bisection on K of 'a rest at x0 + {delta:g} m slips' with the "
              f"simulator (interval widened by k*delta = {k * delta:.1e} N)")
    interval = (br.lo, br.hi + k * delta)
    return Landmark(name, kind, fs, interval, method,
                    br.converged and interval[0] <= fs <= interval[1], x0, br.evaluations,
                    {"simulated_threshold": br.mid})


# -- grazing and target entry ------------------------------------------------------------
def _grows_from(rmap: ReturnMap, x: float, K: float) -> bool:
    """The orbit released at rest at ``x`` comes back further out (or hits a stop)."""
    pt = rmap.evaluate(x, K)
    if pt.half.kind == "impact" or pt.full.kind == "impact":
        return True
    if not pt.defined:
        return False
    return rmap.side * (pt.x - x) > 0.0


def _threshold_crossing(rmap: ReturnMap, x: float, k_lo: float, k_hi: float, tol: float
                        ) -> Bracket | None:
    if _grows_from(rmap, x, k_lo) or not _grows_from(rmap, x, k_hi):
        return None
    return bisect_predicate(lambda K: _grows_from(rmap, x, K), k_lo, k_hi, tol=tol,
                            check_ends=False)


def locate_grazing(maps: tuple[ReturnMap, ReturnMap], k_lo: float, k_hi: float, *,
                   tol: float = 1e-5) -> Landmark:
    name, kind = "grazing", "grazing of a stop (zero-velocity contact)"
    p = maps[0].params
    method = ("bisection on K of the sign of P(stop) - stop for the orbit released at rest "
              "on the stop (an impact counts as growth), on both stops; the lower gain")
    found = []
    for rmap in maps:
        stop = p["plant.x_max"] if rmap.side > 0 else p["plant.x_min"]
        if _grows_from(rmap, stop, k_lo):
            found.append((Bracket(k_lo, k_lo, 1, True), stop,
                          "open" if rmap.side > 0 else "closed"))
            continue
        br = _threshold_crossing(rmap, stop, k_lo, k_hi, tol)
        if br is not None:
            found.append((br, stop, "open" if rmap.side > 0 else "closed"))
    if not found:
        return Landmark.not_found(name, kind, method + f": no grazing for K in [{k_lo:g}, "
                                  f"{k_hi:g}] N")
    br, stop, which = min(found, key=lambda f: f[0].mid)
    return _from_bracket(name, kind, br, method, stop, stop=which)


def locate_target_entry(maps: tuple[ReturnMap, ReturnMap], target: TargetRegion, k_lo: float,
                        k_hi: float, *, tol: float = 1e-5) -> Landmark:
    name, kind = "target_entry", f"stable cycle enters the target region ({target.stop})"
    rmap = maps[0] if target.stop == "open" else maps[1]
    x = target.x_threshold
    method = (f"bisection on K of the sign of P(x) - x at the ellipse's nearest point "
              f"x = {x * 1e3:.4g} mm, v = 0 (the cycle first enters at its turning point)")
    if not k_lo < k_hi:
        return Landmark.not_found(name, kind, method + f": no stable non-impacting cycle "
                                  f"(gains [{k_lo:g}, {k_hi:g}] N)")
    if _grows_from(rmap, x, k_lo):
        return Landmark(name, kind, k_lo, (k_lo, k_lo), method + "; inside from the lower end "
                        "of the interval", True, x)
    br = _threshold_crossing(rmap, x, k_lo, k_hi, tol)
    if br is None:
        return Landmark.not_found(name, kind, method + f": not entered for K in [{k_lo:g}, "
                                  f"{k_hi:g}] N")
    return _from_bracket(name, kind, br, method, x)


# -- regions -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Region:
    """A range of gains with one set of attractors (Fig. 7, Table III)."""

    name: str
    interval: tuple[float, float]
    lower: str | None
    upper: str | None
    description: str

    def to_dict(self) -> dict:
        bounds = " and ".join(b for b in (self.lower, self.upper) if b)
        return {"name": self.name, "interval": list(self.interval),
                "K": [self.interval[0], self.interval[1]],
                "method": f"between the landmarks {bounds}" if bounds else "whole range",
                "lower": self.lower, "upper": self.upper, "description": self.description}
