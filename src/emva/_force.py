"""Force of one magnet ``F(i, g)`` and its inverse, as the kernels read them (private).

The table layout is that of :class:`emva.digital.actuator.ForceTable`: code 0,
the inverse-square law as the unit-current gap curve; code 2, a bicubic
Hermite table on a uniform ``(i, g)`` grid.
"""

import math

import numba as nb

from ._curve import curve_eval

__all__ = ["FORCE_BICUBIC", "FORCE_CLOSED_FORM", "current_for", "force_ig"]

FORCE_CLOSED_FORM = 0.0
FORCE_BICUBIC = 2.0


@nb.njit(cache=True)
def _bicubic(M, i, g):
    """Bicubic Hermite patch on a uniform (i, g) grid; see ForceTable."""
    di = M[2]
    ni = int(M[3])
    dg = M[5]
    ng = int(M[6])
    si = (i - M[1]) / di
    p = int(math.floor(si))
    if p < 0:
        p = 0
    elif p > ni - 1:
        p = ni - 1
    s = si - p
    sg = (g - M[4]) / dg
    q = int(math.floor(sg))
    if q < 0:
        q = 0
    elif q > ng - 1:
        q = ng - 1
    t = sg - q
    ws0 = (2.0 * s - 3.0) * s * s + 1.0
    ws1 = (3.0 - 2.0 * s) * s * s
    ds0 = ((s - 2.0) * s + 1.0) * s
    ds1 = (s - 1.0) * s * s
    wt0 = (2.0 * t - 3.0) * t * t + 1.0
    wt1 = (3.0 - 2.0 * t) * t * t
    dt0 = ((t - 2.0) * t + 1.0) * t
    dt1 = (t - 1.0) * t * t
    total = 0.0
    for a in range(2):
        wa = ws0 if a == 0 else ws1
        da = ds0 if a == 0 else ds1
        for b in range(2):
            wb = wt0 if b == 0 else wt1
            db = dt0 if b == 0 else dt1
            base = 7 + 4 * ((p + a) * (ng + 1) + q + b)
            total += (M[base] * wa * wb + M[base + 1] * da * wb + M[base + 2] * wa * db
                      + M[base + 3] * da * db)
    return total if total > 0.0 else 0.0


@nb.njit(cache=True, inline="always")
def force_ig(M, i, g):
    """Force of one magnet with current ``i`` at gap ``g``."""
    if M[0] == FORCE_CLOSED_FORM:
        return i * i * curve_eval(M, g)  # M is the unit-current GapCurve
    return _bicubic(M, i, g)


@nb.njit(cache=True)
def current_for(M, f, g):
    """Current giving force ``f`` at gap ``g`` (force-to-current inversion)."""
    if f <= 0.0:
        return 0.0
    if M[0] == FORCE_CLOSED_FORM:
        return math.sqrt(f / curve_eval(M, g))
    i_top = M[1] + M[2] * M[3]
    top = _bicubic(M, i_top, g)
    if f >= top:  # beyond the table: extrapolate with F ~ i^2
        return i_top * math.sqrt(f / top) if top > 0.0 else 1e6
    lo = M[1]
    flo = _bicubic(M, lo, g) - f
    if flo >= 0.0:
        return lo
    hi = i_top
    fhi = top - f
    keep = 0
    for _it in range(100):
        if hi - lo <= 1e-13 * i_top:
            break
        c = hi - fhi * (hi - lo) / (fhi - flo)
        if not (lo < c < hi):
            c = 0.5 * (lo + hi)
        fc = _bicubic(M, c, g) - f
        if fc < 0.0:
            lo = c
            flo = fc
            if keep == -1:
                fhi *= 0.5
            keep = -1
        else:
            hi = c
            fhi = fc
            if keep == 1:
                flo *= 0.5
            keep = 1
    return 0.5 * (lo + hi)
