"""Limit cycles as fixed points of the return map, with their multiplier."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .returnmap import ReturnMap

__all__ = ["Cycle", "CycleNotFound", "find_cycle"]


class CycleNotFound(RuntimeError):
    """Newton's method on ``P(x) - x`` did not converge to a defined cycle."""


@dataclass(frozen=True)
class Cycle:
    """A periodic orbit through ``x`` on the section, at gain ``K``.

    ``x_half`` is its turning point on the other side, ``multiplier`` is
    ``P'(x)`` (the cycle is stable when ``|P'| < 1``), ``period`` the time of
    one oscillation, ``residual`` ``|P(x) - x|`` (m) at the returned point.
    """

    K: float
    x: float
    x_half: float
    multiplier: float
    period: float
    residual: float
    side: int = 1

    @property
    def stable(self) -> bool:
        return abs(self.multiplier) < 1.0

    @property
    def kind(self) -> str:
        return "stable" if self.stable else "unstable"

    def to_dict(self) -> dict:
        return {"K": self.K, "x": self.x, "x_half": self.x_half, "multiplier": self.multiplier,
                "period": self.period, "residual": self.residual, "stability": self.kind}


def find_cycle(rmap: ReturnMap, K: float, x_guess: float, *, tol: float = 1e-13,
               max_iter: int = 30) -> Cycle:
    """Newton's method on ``G(x) = P(x; K) - x`` from ``x_guess``.

    Steps are damped so that the iterate stays where ``P`` is defined.
    Raises :class:`CycleNotFound` when that fails.
    """
    x = float(x_guess)
    for _ in range(max_iter):
        lin = rmap.linearize(x, K)
        if not lin.defined:
            raise CycleNotFound(f"K = {K:g} N: the return map is not defined at x = {x:.9g} m "
                                f"({lin.point.half.kind}, {lin.point.full.kind})")
        g = lin.P - x
        slope = lin.P_x - 1.0
        if slope == 0.0:
            raise CycleNotFound(f"K = {K:g} N: P'(x) = 1 at x = {x:.9g} m (a fold)")
        step = -g / slope
        if abs(g) <= tol:
            return Cycle(float(K), x, lin.point.half.x, lin.P_x, lin.point.period, abs(g),
                         rmap.side)
        for _half in range(30):
            trial = x + step
            if not math.isnan(rmap(trial, K)):
                break
            step *= 0.5
        else:
            raise CycleNotFound(f"K = {K:g} N: no defined Newton step from x = {x:.9g} m")
        x = trial
        if abs(step) <= 1e-3 * tol:
            break
    lin = rmap.linearize(x, K)
    g = lin.P - x if lin.defined else math.inf
    if abs(g) <= 100 * tol:
        return Cycle(float(K), x, lin.point.half.x, lin.P_x, lin.point.period, abs(g), rmap.side)
    raise CycleNotFound(f"K = {K:g} N: Newton did not converge from x = {x_guess:.9g} m "
                        f"(|P(x) - x| = {g:.3g} m)")
