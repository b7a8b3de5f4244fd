"""What the analysis needs from the model: the gain-only law, the natural
period, a parameter set at another current limit.

The bifurcation analysis is that of the paper (§V-A): the closed loop
``u = K sgn(v)`` saturated to the coil bounds, without kick-off and without
dead zone, with ``K`` the parameter.
"""

from __future__ import annotations

import math

from ..control import KeyOnLaw
from ..params import Params

__all__ = ["gain_law", "natural_period", "with_imax"]


def gain_law(K: float, saturate: bool = True) -> KeyOnLaw:
    """``u = K sgn(v)`` saturated (eq. (16)-(17)), no kick-off, no dead zone."""
    return KeyOnLaw(K=float(K), law="paper", eps=0.0, kickoff=None, saturate=saturate)


def natural_period(params: Params) -> float:
    """``2 pi sqrt(m / k)``: the period of the free undamped armature."""
    return 2.0 * math.pi * math.sqrt(params["plant.m"] / params["plant.k"])


def with_imax(params: Params, imax: float | None) -> Params:
    """The set with ``magnet.Imax = imax`` (the catch current is kept within it)."""
    if imax is None or float(imax) == params["magnet.Imax"]:
        return params
    imax = float(imax)
    return params.replace({"magnet.Imax": imax,
                           "control.catch_current": min(params["control.catch_current"], imax)})
