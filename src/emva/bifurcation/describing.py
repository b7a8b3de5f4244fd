"""The describing-function estimate of the cycles (the paper's method, [46]).

While the coil bounds do not bite, ``u = K sgn(v)`` makes the non-spring,
non-viscous force a function of the velocity only, so the loop is the linear
plant ``G(s) = s / (m s^2 + b s + k)`` (force to velocity) closed through the
static nonlinearity ``f(v) = (K - Fc - (Fs - Fc) exp(-|v/vs|^delta)) sgn(v)``.
One-harmonic balance ``G(jw) N(V) = 1`` for a velocity
amplitude ``V`` gives the cycles: the intersections of the Nyquist curve with
``-1/N`` that python-control's :func:`control.describing_function_response`
finds (its negative-feedback convention takes ``-f``), here in closed form.
The position amplitude is ``V / w``; a cycle is stable when ``N`` decreases
with ``V``. The estimate ignores the saturation and the stops and cannot see
the equilibrium set: compare it with the exact branch of :mod:`.continuation`.
python-control's objects for the same loop (:class:`KeyOnFrictionNonlinearity`,
:func:`plant_transfer_function`) live in :mod:`.describing_control`, loaded
only when asked for (python-control takes seconds to import).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq, minimize_scalar

from ..params import Params

__all__ = ["DescribingFunctionCycle", "DescribingFunctionEstimate",
           "describing_function_estimate", "friction_gain"]


def friction_gain(params: Params, K: float, V: float) -> float:
    """``N_f(V)``: the describing function of ``f`` at velocity amplitude ``V``
    (positive when the control beats the friction)."""
    f = params.friction
    if V <= 0.0:
        return math.inf if K > f["Fs"] else -math.inf
    stribeck = _stribeck_integral(V / f["vs"], f["delta"])
    return (4.0 * (K - f["Fc"]) - 2.0 * (f["Fs"] - f["Fc"]) * stribeck) / (math.pi * V)


@lru_cache(maxsize=65536)
def _stribeck_integral(a: float, delta: float) -> float:
    """``int_0^pi exp(-(a sin t)^delta) sin t dt`` (cached: it does not depend on K)."""
    def f(th: float) -> float:
        return math.exp(-(a * math.sin(th)) ** delta) * math.sin(th)

    # for a large amplitude (a >> 1) the integrand lives within ~1/a of 0: split there
    cut = min(0.5 * math.pi, 40.0 / a) if a > 0 else 0.5 * math.pi
    value, _ = quad(f, 0.0, cut, limit=200)
    if cut < 0.5 * math.pi:
        value += quad(f, cut, 0.5 * math.pi, limit=200)[0]
    return 2.0 * value


@dataclass(frozen=True)
class DescribingFunctionCycle:
    """One harmonic-balance cycle: position amplitude ``X`` (m) about ``x0``."""

    K: float
    X: float
    V: float
    omega: float
    stable: bool

    def to_dict(self) -> dict:
        return {"K": self.K, "X": self.X, "V": self.V, "omega": self.omega,
                "stability": "stable" if self.stable else "unstable"}


@dataclass(frozen=True)
class DescribingFunctionEstimate:
    """Cycles predicted by the describing function at each gain, and its fold."""

    x0: float
    cycles: tuple[DescribingFunctionCycle, ...]
    fold_K: float
    fold_X: float
    hopf_K: float
    curve_K: np.ndarray
    curve_X: np.ndarray
    curve_stable: np.ndarray

    def branch(self, stable: bool) -> tuple[np.ndarray, np.ndarray]:
        sel = [c for c in self.cycles if c.stable == stable]
        return np.array([c.K for c in sel]), np.array([c.X for c in sel])

    def to_dict(self) -> dict:
        return {"fold_K": self.fold_K, "fold_X": self.fold_X, "hopf_K": self.hopf_K,
                "cycles": [c.to_dict() for c in self.cycles]}

    def fold_landmark(self) -> dict:
        return {"K": self.fold_K, "X": self.fold_X,
                "method": "describing function: least K balancing N(V) = b over V "
                          "(bounded Brent minimisation)"}


def _balance_gain(params: Params, V: float) -> float:
    """The gain whose describing function balances the damping at amplitude ``V``:
    ``K = Fc + (Fs - Fc) S(V/vs) / 2 + pi b V / 4`` (``N_f`` is affine in ``K``,
    and ``G(j w0) = 1/b`` at the resonance)."""
    f = params.friction
    stribeck = _stribeck_integral(V / f["vs"], f["delta"]) if f["Fs"] != f["Fc"] else 0.0
    return f["Fc"] + 0.5 * (f["Fs"] - f["Fc"]) * stribeck + 0.25 * math.pi * f["b"] * V


def describing_function_estimate(params: Params, gains, *, amplitudes: int = 240
                                 ) -> DescribingFunctionEstimate:
    """Harmonic-balance cycles at each gain.

    ``G(jw)`` is real only at the resonance ``w0`` where it is ``1/b``, so the
    cycles are the amplitudes with ``N_f(V) = b``. ``N_f`` is affine in ``K``:
    the balancing gain ``K(V)`` is explicit (:func:`_balance_gain`), and the
    cycles at ``K`` are the roots of ``K(V) = K``, bracketed on a geometric
    amplitude grid and refined by Brent's method. The same intersections are
    what python-control's :func:`control.describing_function_response` finds
    on the Nyquist plot (a test checks it); the closed form also covers
    ``b = 0`` (no resonance peak: ``G(j w0)`` is infinite) and a friction-free
    valve. A cycle is stable when ``N_f`` decreases with ``V``.
    """
    w0 = math.sqrt(params["plant.k"] / params["plant.m"])
    span = params["plant.x_max"] - params["plant.x_min"]
    V = np.geomspace(1e-9 * w0 * span, 1.5 * w0 * span, amplitudes)
    k_of_v = np.array([_balance_gain(params, v) for v in V])
    cycles: list[DescribingFunctionCycle] = []
    for K in gains:
        K = float(K)
        gap = k_of_v - K
        for i in np.flatnonzero(gap[:-1] * gap[1:] <= 0):
            if gap[i] == gap[i + 1]:
                continue
            a = float(brentq(lambda v, K=K: _balance_gain(params, v) - K, V[i], V[i + 1],
                             xtol=1e-16, rtol=1e-13))
            slope = friction_gain(params, K, a * 1.0001) - friction_gain(params, K, a * 0.9999)
            cycles.append(DescribingFunctionCycle(K, a / w0, a, w0, bool(slope < 0.0)))
    # the fold of the estimate: least balancing gain over the amplitude
    res = minimize_scalar(lambda lv: _balance_gain(params, math.exp(lv)),
                          bounds=(math.log(V[0]), math.log(V[-1])), method="bounded",
                          options={"xatol": 1e-10})
    v_fold = math.exp(res.x)
    vc = np.geomspace(V[0], V[-1], 400)
    kc = np.array([_balance_gain(params, v) for v in vc])
    return DescribingFunctionEstimate(params.x0, tuple(cycles), float(res.fun), v_fold / w0,
                                      params["friction.Fs"], kc, vc / w0, vc >= v_fold)
