"""The boundary between the basins of the equilibrium set and the stable cycle
in Region II, for every gain between the fold and the Hopf point.

Between the fold and the sliding bifurcation it is the unstable cycle (a
fixed point of the return map with multiplier ``> 1``). Past the sliding
bifurcation no unstable cycle exists: orbits released on the section outside
the equilibrium set all grow, so the boundary on the section is the edge of
the set itself, ``x0 + (Fs - K)/k``, which shrinks to ``x0`` at the Hopf
point. (In the phase plane the boundary is then the orbit that arrives at the
edge with zero velocity; :func:`edge_orbit` traces it.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from ..params import Params
from ..simulate import Plant
from .continuation import CycleBranch
from .equilibria import equilibrium_set
from .landmarks import Landmark
from .returnmap import ReturnMap

__all__ = ["Separatrix", "edge_orbit", "separatrix"]


@dataclass(frozen=True)
class Separatrix:
    """Basin boundary on the section at each gain: ``x`` (m), ``x_half`` its
    counterpart on the other side, ``kind`` ``unstable cycle`` or
    ``edge of the equilibrium set``, ``multiplier`` (NaN on the edge)."""

    K: np.ndarray
    x: np.ndarray
    x_half: np.ndarray
    kind: np.ndarray
    multiplier: np.ndarray
    sliding: Landmark

    def __len__(self) -> int:
        return int(self.K.size)

    def to_rows(self) -> list[dict]:
        return [{"K": float(k), "x": float(x), "x_half": float(xh), "kind": str(kd),
                 "multiplier": float(m)}
                for k, x, xh, kd, m in zip(self.K, self.x, self.x_half, self.kind,
                                           self.multiplier, strict=True)]


def separatrix(rmap: ReturnMap, branch: CycleBranch, fold: Landmark, sliding: Landmark,
               hopf: Landmark, *, points: int = 60) -> Separatrix:
    """The basin boundary at ``points`` gains from the fold to the Hopf point, both
    included (clustered next to the fold, where the unstable cycle lives)."""
    empty = np.zeros(0)
    if fold.K is None or hopf.K is None or sliding.K is None or fold.K >= hopf.K:
        return Separatrix(empty, empty, empty, np.zeros(0, dtype=object), empty, sliding)
    k_f, k_s, k_h = fold.interval[1], sliding.K, hopf.K
    n_cycle = max(4, points // 4) if k_s > k_f else 0
    gains = np.concatenate([np.linspace(k_f, k_s, n_cycle, endpoint=False),
                            np.linspace(k_s, k_h, points - n_cycle)])
    K_out, x_out, xh_out, kind, mult = [], [], [], [], []
    x_fold = fold.x if fold.x is not None else float(branch.x[0])
    for K in gains:
        K = float(K)
        eq = equilibrium_set(rmap.params, K, plant=rmap.plant, saturate=rmap.saturate)
        if not eq.stable:
            continue
        if K < k_s:
            cycle = _unstable_cycle(rmap, K, eq, x_fold)
            if cycle is not None:
                K_out.append(K)
                x_out.append(cycle[0])
                xh_out.append(cycle[1])
                kind.append("unstable cycle")
                mult.append(cycle[2])
                continue
        K_out.append(K)
        x_out.append(eq.hi if rmap.side > 0 else eq.lo)
        xh_out.append(eq.lo if rmap.side > 0 else eq.hi)
        kind.append("edge of the equilibrium set")
        mult.append(math.nan)
    return Separatrix(np.array(K_out), np.array(x_out), np.array(xh_out),
                      np.array(kind, dtype=object), np.array(mult), sliding)


def _unstable_cycle(rmap: ReturnMap, K: float, eq, x_fold: float
                    ) -> tuple[float, float, float] | None:
    """The unstable fixed point between the set's edge (where ``P(x) < x``) and
    the peak of ``P(x) - x`` next to the fold (where ``P(x) > x``), by Brent."""
    side = rmap.side
    edge = (eq.hi if side > 0 else eq.lo) + side * 1e-10

    def gain(x: float) -> float:
        p = rmap(x, K)
        return -1.0 if math.isnan(p) else side * (p - x)

    span = abs(x_fold - edge)
    res = minimize_scalar(lambda x: -gain(x), bounds=tuple(sorted((edge, x_fold + side * span))),
                          method="bounded", options={"xatol": 1e-11})
    peak = float(res.x)
    if gain(edge) >= 0.0 or gain(peak) <= 0.0:
        return None
    x = float(brentq(gain, *sorted((edge, peak)), xtol=1e-15, rtol=1e-14))
    lin = rmap.linearize(x, K)
    return x, lin.point.half.x, lin.P_x


def edge_orbit(params: Params, K: float, *, side: int = -1, saturate: bool = True,
               n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """The orbit arriving with zero velocity at the ``side`` edge of the rest set.

    It is traced backward in time from the edge, on the smooth vector field of
    the direction of motion that reaches it, with
    :func:`scipy.integrate.solve_ivp`, until it is back at the opposite edge (or
    its velocity vanishes, or two periods). Past the sliding bifurcation this
    orbit and its mirror bound the basin of the equilibrium set, a thin lens
    around it. Returns ``(x, v)`` in forward time order, empty when the set is.
    """
    eq = equilibrium_set(params, K, saturate=saturate)
    if not eq.stable:
        return np.zeros(0), np.zeros(0)
    plant = Plant.from_params(params)
    m, k, x0 = params["plant.m"], params["plant.k"], params.x0
    f = params.friction
    s = side  # the motion towards the edge at x0 + side*w has sign(v) = side

    def rhs(_t, y):
        x, v = y
        lower, upper = plant.force_bounds(x)
        u = s * K
        if saturate:
            u = min(K, float(upper)) if s > 0 else -min(K, -float(lower))
        w = s * v
        q = abs(w / f["vs"]) ** f["delta"]
        # w < 0 only in rejected trial steps: the continuation of the Stribeck
        # term there is capped (a thin layer, tiny vs, would overflow exp)
        friction = s * (f["Fc"] + (f["Fs"] - f["Fc"]) * math.exp(-q if w >= 0 else min(q, 50.0))) \
            + f["b"] * v
        return [v, (-k * (x - x0) - friction + u) / m]

    edge = eq.hi if side > 0 else eq.lo
    other = eq.lo if side > 0 else eq.hi

    def stopped(_t, y):
        return y[1]

    def across(_t, y):
        return y[0] - other

    stopped.terminal = True  # type: ignore[attr-defined]
    across.terminal = True  # type: ignore[attr-defined]
    # leave the edge backward with a tiny velocity of the arriving direction; the
    # orbit creeps out of the opposite edge's neighbourhood (it leaves that edge
    # in forward time), so it is followed back until it reaches it, at most 2 periods
    period = 2 * math.pi * math.sqrt(m / k)
    sol = solve_ivp(rhs, (0.0, -2 * period), [edge, s * 1e-12], events=[stopped, across],
                    rtol=1e-10, atol=[1e-14, 1e-11], dense_output=True, max_step=period / 200)
    t_stop = float(sol.t[-1])
    t = np.linspace(t_stop, 0.0, n)
    y = sol.sol(t)
    return y[0], y[1]
