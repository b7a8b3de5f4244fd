"""Bracketing root finders that report the interval they end with.

Every located point in this package carries the interval that brackets it
(BifurcationKit-style honesty), so the finder here returns a :class:`Bracket`
rather than a bare number.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Bracket", "bisect_predicate"]


@dataclass(frozen=True)
class Bracket:
    """``predicate(lo)`` is false and ``predicate(hi)`` true.

    ``converged`` says whether the width reached the requested tolerance;
    ``evaluations`` counts the calls of the tested function.
    """

    lo: float
    hi: float
    evaluations: int
    converged: bool

    @property
    def mid(self) -> float:
        return 0.5 * (self.lo + self.hi)

    @property
    def width(self) -> float:
        return self.hi - self.lo


def bisect_predicate(predicate: Callable[[float], bool], lo: float, hi: float, *,
                     tol: float, max_iter: int = 200, check_ends: bool = True) -> Bracket:
    """Bisect a monotone predicate: false at ``lo``, true at ``hi``.

    With ``check_ends`` the two ends are evaluated first and a
    :class:`ValueError` says which one does not hold.
    """
    n = 0
    if check_ends:
        if predicate(lo):
            raise ValueError(f"bisection: the predicate already holds at the lower end {lo:g}")
        if not predicate(hi):
            raise ValueError(f"bisection: the predicate does not hold at the upper end {hi:g}")
        n = 2
    for _ in range(max_iter):
        if hi - lo <= tol:
            break
        mid = 0.5 * (lo + hi)
        n += 1
        if predicate(mid):
            hi = mid
        else:
            lo = mid
    return Bracket(lo, hi, n, hi - lo <= tol)
