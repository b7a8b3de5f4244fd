"""Pseudo-arclength continuation of cycles in the gain, through folds.

The cycles are the zero set of ``G(x, K) = P(x; K) - x`` (:mod:`.returnmap`).
The curve is followed on the scaled plane ``(xi, K)`` with
``xi = (x - x0) / x_scale`` so that millimetres of amplitude and newtons of
gain weigh alike: tangent predictor, Newton corrector on
``[G, t . (z - z_pred)] = 0``, step halving when the corrector fails or the
orbit leaves the domain of the map (it sticks in the equilibrium set or hits a
stop), step growth when it converges fast. A fold is where the ``K``
component of the tangent changes sign (``P' = 1``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import EmvaInputError
from .cycles import Cycle, CycleNotFound, find_cycle
from .returnmap import Linearization, ReturnMap

__all__ = ["BranchEnd", "ContinuationOptions", "CycleBranch", "continue_cycles"]


@dataclass(frozen=True)
class ContinuationOptions:
    """Settings of :func:`continue_cycles` (scaled units, see the module)."""

    ds: float = 0.2
    ds_min: float = 1e-6
    ds_max: float = 1.5
    x_scale: float = 1e-4
    k_range: tuple[float, float] = (0.0, 30.0)
    max_steps: int = 400
    newton_tol: float = 1e-13
    newton_max_iter: int = 8
    max_turn: float = 0.35
    xi_min: float = 1e-4

    def __post_init__(self) -> None:
        if not 0 < self.ds_min <= self.ds <= self.ds_max:
            raise EmvaInputError("continuation: expected 0 < ds_min <= ds <= ds_max "
                                 f"(got {self.ds_min:g}, {self.ds:g}, {self.ds_max:g})")
        if self.x_scale <= 0 or self.k_range[0] >= self.k_range[1]:
            raise EmvaInputError("continuation: x_scale must be > 0 and k_range increasing")


@dataclass(frozen=True)
class BranchEnd:
    """Why the branch stops at one end.

    ``reason``: ``equilibrium set`` (the orbit next to the last point sticks:
    the cycle runs into the rest set), ``stop`` (it hits a stop: grazing),
    ``x0`` (the amplitude shrinks below ``xi_min * x_scale``: the cycle is born
    from, or dies in, the point ``x0``),
    ``k range``, ``max steps`` or ``corrector`` (Newton failed at the
    smallest step). ``K``/``x``: the last point on the branch.
    """

    reason: str
    K: float
    x: float


@dataclass(frozen=True)
class CycleBranch:
    """Points ``(K, x)`` of one continued branch of cycles, in arclength order.

    ``x_half`` is the turning point on the other side, ``multiplier`` ``P'``;
    ``folds`` lists ``i`` where a fold lies between points ``i`` and ``i + 1``;
    ``start`` is the index of the cycle the continuation started from.
    """

    K: np.ndarray
    x: np.ndarray
    x_half: np.ndarray
    multiplier: np.ndarray
    period: np.ndarray
    side: int
    ends: tuple[BranchEnd, BranchEnd]
    folds: tuple[int, ...]
    evaluations: int
    start: int = 0

    @property
    def stable(self) -> np.ndarray:
        return np.abs(self.multiplier) < 1.0

    def __len__(self) -> int:
        return int(self.K.size)

    def segments(self) -> list[tuple[int, int]]:
        """Index ranges ``[i, j)`` of constant stability."""
        out, start = [], 0
        st = self.stable
        for i in range(1, len(self)):
            if st[i] != st[i - 1]:
                out.append((start, i))
                start = i
        out.append((start, len(self)))
        return out

    def cycles_at(self, rmap: ReturnMap, K: float) -> list[Cycle]:
        """Every cycle of the branch at gain ``K``, refined by Newton at fixed ``K``."""
        found: list[Cycle] = []
        for i in range(len(self) - 1):
            k1, k2 = self.K[i], self.K[i + 1]
            if not (min(k1, k2) <= K <= max(k1, k2)) or k1 == k2:
                continue
            s = (K - k1) / (k2 - k1)
            guess = self.x[i] + s * (self.x[i + 1] - self.x[i])
            try:
                cyc = find_cycle(rmap, K, guess)
            except CycleNotFound:
                continue
            if all(abs(cyc.x - c.x) > 1e-9 for c in found):
                found.append(cyc)
        return sorted(found, key=lambda c: c.x)

    def to_rows(self) -> list[dict]:
        return [{"K": float(k), "x": float(x), "x_half": float(xh), "multiplier": float(m),
                 "period": float(T), "stability": "stable" if abs(m) < 1 else "unstable"}
                for k, x, xh, m, T in zip(self.K, self.x, self.x_half, self.multiplier,
                                           self.period, strict=True)]

    def plot(self, path=None):
        from ..plotting.bifurcation import plot_branch

        return plot_branch(self, path)


@dataclass
class _Point:
    xi: float
    K: float
    lin: Linearization
    t: np.ndarray


class _Tracer:
    def __init__(self, rmap: ReturnMap, opts: ContinuationOptions):
        self.rmap = rmap
        self.opts = opts
        self.x0 = rmap.x0
        self.evaluations = 0

    def x_of(self, xi: float) -> float:
        return self.x0 + self.rmap.side * xi * self.opts.x_scale

    def lin(self, xi: float, K: float) -> Linearization:
        self.evaluations += 5
        return self.rmap.linearize(self.x_of(xi), K)

    def gradient(self, lin: Linearization) -> np.ndarray:
        # G = (P - x) / x_scale in the scaled coordinate xi
        return np.array([lin.P_x - 1.0, self.rmap.side * lin.P_K / self.opts.x_scale])

    def residual(self, lin: Linearization) -> float:
        return self.rmap.side * (lin.P - lin.x) / self.opts.x_scale

    def tangent(self, lin: Linearization, previous: np.ndarray) -> np.ndarray:
        g = self.gradient(lin)
        t = np.array([-g[1], g[0]])
        t /= np.linalg.norm(t)
        return t if float(t @ previous) >= 0.0 else -t

    def correct(self, z_pred: np.ndarray, t: np.ndarray) -> tuple[_Point | None, int, str]:
        z = z_pred.copy()
        tol = self.opts.newton_tol / self.opts.x_scale
        for it in range(1, self.opts.newton_max_iter + 1):
            if z[0] <= self.opts.xi_min:
                # the cycle shrinks to x0: past it the iterate would be on the mirror
                # section, a different branch
                return None, it, "x0"
            lin = self.lin(z[0], z[1])
            if not lin.defined:
                return None, it, _failure(lin)
            g = self.residual(lin)
            jac = np.array([self.gradient(lin), t])
            rhs = np.array([g, float(t @ (z - z_pred))])
            try:
                dz = np.linalg.solve(jac, -rhs)
            except np.linalg.LinAlgError:
                return None, it, "corrector"
            z = z + dz
            if abs(g) <= tol and float(np.linalg.norm(dz)) <= 1e-9:
                lin = self.lin(z[0], z[1])
                if not lin.defined:
                    return None, it, _failure(lin)
                return _Point(z[0], z[1], lin, t), it, ""
        return None, self.opts.newton_max_iter, "corrector"

    def trace(self, start: _Point, direction: int) -> tuple[list[_Point], str]:
        opts = self.opts
        t = start.t if start.t[1] * direction > 0 else -start.t
        here = _Point(start.xi, start.K, start.lin, t)
        ds = opts.ds
        out: list[_Point] = []
        reason = "max steps"
        for _ in range(opts.max_steps):
            z_pred = np.array([here.xi, here.K]) + ds * here.t
            if not opts.k_range[0] <= z_pred[1] <= opts.k_range[1]:
                if ds > opts.ds_min * 4 and _inside(here.K, opts.k_range):
                    ds = max(opts.ds_min, 0.5 * ds)
                    continue
                reason = "k range"
                break
            new, iters, why = self.correct(z_pred, here.t)
            if new is not None:
                new.t = self.tangent(new.lin, here.t)
                turn = math.acos(max(-1.0, min(1.0, float(new.t @ here.t))))
                if turn > opts.max_turn and ds > opts.ds_min:
                    new = None
                    why = why or "turn"
            if new is None:
                if ds <= opts.ds_min:
                    reason = {"stick": "equilibrium set", "impact": "stop",
                              "x0": "x0"}.get(why, "corrector")
                    break
                ds = max(opts.ds_min, 0.5 * ds)
                continue
            out.append(new)
            here = new
            if iters <= 2:
                ds = min(opts.ds_max, 1.6 * ds)
            elif iters >= 5:
                ds = max(opts.ds_min, 0.5 * ds)
        return out, reason


def _inside(K: float, k_range: tuple[float, float]) -> bool:
    return k_range[0] < K < k_range[1]


def _failure(lin: Linearization) -> str:
    pt = lin.point
    kinds = (pt.half.kind, pt.full.kind)
    if "impact" in kinds:
        return "impact"
    if "stick" in kinds:
        return "stick"
    return "stick" if math.isnan(lin.P_x) else "corrector"


def continue_cycles(rmap: ReturnMap, start: Cycle,
                    options: ContinuationOptions | None = None) -> CycleBranch:
    """Follow the branch through ``start`` both ways until it leaves the map's
    domain, the gain range, or the step budget."""
    opts = options or ContinuationOptions()
    tracer = _Tracer(rmap, opts)
    xi0 = rmap.side * (start.x - rmap.x0) / opts.x_scale
    lin0 = tracer.lin(xi0, start.K)
    if not lin0.defined:
        raise CycleNotFound(f"K = {start.K:g} N: the start cycle is not in the map's domain")
    t0 = tracer.tangent(lin0, np.array([0.0, 1.0]))
    p0 = _Point(xi0, start.K, lin0, t0)
    down, why_down = tracer.trace(p0, -1)
    up, why_up = tracer.trace(p0, +1)
    pts = list(reversed(down)) + [p0] + up
    K = np.array([p.K for p in pts])
    x = np.array([tracer.x_of(p.xi) for p in pts])
    tk = np.array([p.t[1] for p in pts])
    # make the tangents share one orientation along the branch before reading folds
    for i in range(len(down)):
        tk[i] = -tk[i]
    folds = tuple(i for i in range(len(pts) - 1) if tk[i] * tk[i + 1] < 0)
    ends = (BranchEnd(why_down, float(K[0]), float(x[0])),
            BranchEnd(why_up, float(K[-1]), float(x[-1])))
    return CycleBranch(
        K=K, x=x,
        x_half=np.array([p.lin.point.half.x for p in pts]),
        multiplier=np.array([p.lin.P_x for p in pts]),
        period=np.array([p.lin.point.period for p in pts]),
        side=rmap.side, ends=ends, folds=folds, evaluations=tracer.evaluations,
        start=len(down))
