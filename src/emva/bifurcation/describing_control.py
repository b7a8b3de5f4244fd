"""python-control's view of the describing-function loop: the nonlinearity
``-f(v)`` as a :class:`control.DescribingFunctionNonlinearity` and the plant
``G(s) = s / (m s^2 + b s + k)``, to cross-check the closed form of
:mod:`.describing` on the Nyquist plot."""

from __future__ import annotations

import math

import control as ct
import numpy as np

from ..params import Params
from .describing import _stribeck_integral

__all__ = ["KeyOnFrictionNonlinearity", "plant_transfer_function"]


class KeyOnFrictionNonlinearity(ct.DescribingFunctionNonlinearity):
    """``-f(v)`` of the module docstring, with its describing function in closed
    form up to one quadrature (negative-feedback convention of python-control)."""

    def __init__(self, K: float, Fc: float, Fs: float, vs: float, delta: float = 1.0):
        super().__init__()
        self.K, self.Fc, self.Fs, self.vs, self.delta = K, Fc, Fs, vs, delta

    @classmethod
    def from_params(cls, params: Params, K: float) -> KeyOnFrictionNonlinearity:
        f = params.friction
        return cls(float(K), f["Fc"], f["Fs"], f["vs"], f["delta"])

    def __call__(self, v):
        v = float(np.asarray(v).reshape(-1)[0])
        if v == 0.0:
            return 0.0
        mag = self.K - self.Fc - (self.Fs - self.Fc) * math.exp(-abs(v / self.vs) ** self.delta)
        return -math.copysign(mag, v)

    def _isstatic(self) -> bool:
        return True

    def gain(self, V: float) -> float:
        """``N_f(V)`` of ``f`` (positive when the control beats the friction)."""
        if V <= 0.0:
            return math.inf if self.K > self.Fs else -math.inf
        stribeck = _stribeck_integral(V / self.vs, self.delta)
        return (4.0 * (self.K - self.Fc) - 2.0 * (self.Fs - self.Fc) * stribeck) / (math.pi * V)

    def describing_function(self, A):
        return complex(-self.gain(float(A)))


def plant_transfer_function(params: Params) -> ct.TransferFunction:
    """``G(s) = s / (m s^2 + b s + k)``: force to velocity."""
    return ct.tf([1.0, 0.0], [params["plant.m"], params["friction.b"], params["plant.k"]])
