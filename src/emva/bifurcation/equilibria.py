"""Equilibrium sets of the closed loop ``u = K sgn(v)`` (Region I-II) and the
unstable equilibrium past the Hopf point.

At rest the armature stays while the friction it needs is within
``[-Fs, Fs]``: with ``F+(x) = -k (x - x0) + min(K, F(Imax, xM - x))`` and
``F-(x) = -k (x - x0) - min(K, F(Imax, x))`` (spring plus the saturated
control on either side of ``v = 0``) the rest set is
``{x : F+(x) <= Fs and F-(x) >= -Fs}``. While the bounds do not bite this is
the closed form ``|x - x0| <= (Fs - K) / k``, which shrinks to the point
``x0`` at ``K = Fs``. Past it ``x0`` is an unstable equilibrium: both slip
directions are possible and their forces cancel there, so the simulator's
deterministic rule keeps it (see :mod:`emva._kernel`, rule 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..params import Params
from ..simulate import Plant, SimulationOptions, simulate
from ._model import gain_law

__all__ = ["EquilibriumCheck", "EquilibriumSet", "check_equilibrium_set", "equilibrium_set",
           "equilibrium_sets"]


@dataclass(frozen=True)
class EquilibriumSet:
    """Rest positions ``[lo, hi]`` (m) at gain ``K`` (N).

    ``lo``/``hi`` are NaN when the set is empty; ``unstable`` is the unstable
    equilibrium (``x0`` for ``K > Fs``) or NaN; ``method`` says how the set was
    obtained (``closed form`` while the bounds do not bite).
    """

    K: float
    lo: float
    hi: float
    unstable: float
    method: str

    @property
    def stable(self) -> bool:
        return not math.isnan(self.lo)

    @property
    def half_width(self) -> float:
        return 0.5 * (self.hi - self.lo) if self.stable else 0.0

    def contains(self, x: float) -> bool:
        return self.stable and self.lo <= x <= self.hi

    def to_dict(self) -> dict:
        return {"K": self.K, "lo": self.lo, "hi": self.hi, "unstable": self.unstable,
                "method": self.method}


def _rest_forces(plant: Plant, K: float, saturate: bool):
    p = plant.params
    k, x0 = p["plant.k"], p.x0

    def f_plus(x: float) -> float:
        u = K
        if saturate:
            u = min(K, float(plant.force_bounds(x)[1]))
        return -k * (x - x0) + u

    def f_minus(x: float) -> float:
        u = K
        if saturate:
            u = min(K, -float(plant.force_bounds(x)[0]))
        return -k * (x - x0) - u

    return f_plus, f_minus


def equilibrium_set(params: Params, K: float, *, plant: Plant | None = None,
                    saturate: bool = True) -> EquilibriumSet:
    """The rest set at gain ``K``: closed form, or roots when the bounds bite."""
    plant = plant or Plant.from_params(params)
    k, x0, fs = params["plant.k"], params.x0, params["friction.Fs"]
    x_min, x_max = params["plant.x_min"], params["plant.x_max"]
    f_plus, f_minus = _rest_forces(plant, K, saturate)
    w = (fs - K) / k
    if saturate:
        edges = np.array([x0 - abs(w), x0 + abs(w)])
        lower, upper = plant.force_bounds(edges)
        free = bool(np.all(upper >= K) and np.all(-lower >= K))
    else:
        free = True
    if free:
        if w >= 0.0:
            return EquilibriumSet(K, max(x0 - w, x_min), min(x0 + w, x_max), math.nan,
                                  "closed form |x - x0| <= (Fs - K)/k")
        return EquilibriumSet(K, math.nan, math.nan, x0,
                              "closed form: empty for K > Fs; x0 is an unstable equilibrium")
    # saturated bounds: F+ - Fs and F- + Fs are decreasing in x (spring dominates)
    method = "roots of F+(x) = Fs and F-(x) = -Fs with the saturated bounds (Brent)"
    lo = _root(lambda x: f_plus(x) - fs, x_min, x_max)
    hi = _root(lambda x: f_minus(x) + fs, x_min, x_max)
    if lo <= hi:
        return EquilibriumSet(K, lo, hi, math.nan, method)
    unstable = _root(lambda x: f_plus(x) + f_minus(x), x_min, x_max)
    return EquilibriumSet(K, math.nan, math.nan, unstable, method)


def _root(fun, a: float, b: float) -> float:
    fa, fb = fun(a), fun(b)
    if fa <= 0.0:
        return a
    if fb >= 0.0:
        return b
    return float(brentq(fun, a, b, xtol=1e-15, rtol=1e-15))


def equilibrium_sets(params: Params, gains, *, saturate: bool = True) -> list[EquilibriumSet]:
    plant = Plant.from_params(params)
    return [equilibrium_set(params, float(K), plant=plant, saturate=saturate) for K in gains]


@dataclass(frozen=True)
class EquilibriumCheck:
    """The simulator's verdict at the edges of a rest set.

    ``inside_rest``: starts at rest ``delta`` inside each edge stayed put;
    ``outside_slip``: starts ``delta`` outside each edge slipped. For an empty
    set: ``inside_rest`` is whether ``x0`` itself stays (the kernel's tie rule)
    and ``outside_slip`` whether ``x0 +- delta`` slip.
    """

    K: float
    delta: float
    inside_rest: bool
    outside_slip: bool

    @property
    def agrees(self) -> bool:
        return self.inside_rest and self.outside_slip


def _moves(params: Params, plant: Plant, K: float, x: float, saturate: bool) -> bool:
    traj = simulate(params, gain_law(K, saturate), x_init=x, t_end=1e-3, plant=plant,
                    options=SimulationOptions(max_events=64))
    return traj.status != "rest" or traj.final["x"] != x


def check_equilibrium_set(params: Params, eq: EquilibriumSet, *, delta: float = 1e-9,
                          saturate: bool = True) -> EquilibriumCheck:
    """Check a rest set against the simulator's Filippov decision at rest."""
    plant = Plant.from_params(params)
    K = eq.K
    if eq.stable:
        inside = [eq.lo + delta, eq.hi - delta] if eq.hi - eq.lo > 2 * delta else [eq.lo]
        outside = [eq.lo - delta, eq.hi + delta]
    else:
        inside = [eq.unstable]
        outside = [eq.unstable - delta, eq.unstable + delta]
    return EquilibriumCheck(
        K, delta,
        inside_rest=not any(_moves(params, plant, K, x, saturate) for x in inside),
        outside_slip=all(_moves(params, plant, K, x, saturate) for x in outside))
