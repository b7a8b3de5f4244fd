"""Compiled evaluation of a :class:`~emva.magnet.GapCurve` (force against gap)."""

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def curve_eval(c, g):
    """Force of one magnet at gap ``g`` for the curve ``c`` (see GapCurve)."""
    if c[0] == 0.0:
        d = g + c[2]
        return c[1] / (d * d)
    g_start = c[3]
    dg = c[4]
    n = int(c[5])
    j = int((g - g_start) / dg)
    if j < 0:
        j = 0
    elif j > n - 1:
        j = n - 1
    s = g - (g_start + j * dg)
    b = 6 + 4 * j
    return ((c[b] * s + c[b + 1]) * s + c[b + 2]) * s + c[b + 3]


@nb.njit(cache=True)
def curve_eval_array(c, g):
    out = np.empty(g.size)
    for i in range(g.size):
        out[i] = curve_eval(c, g[i])
    return out
