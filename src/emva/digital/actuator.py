"""Actuation chain: coils, their hysteresis current controllers, and ``F(i, g)``.

Each coil is driven from the supply ``V`` by a double-band hysteresis
current controller (three levels: ``+V`` below ``iref - band``, freewheel
``0`` up to ``iref + outer_band``, ``-V`` above it until the current is back
at ``iref``). The coil obeys ``d(L(g) i)/dt = m V - R i`` with the
gap-dependent inductance ``L(g) = L_leak + L_c / (g + L_g0)``; the current,
not the force, is what the controller can impose, so the force lags the
request.

The kernel needs the magnet force as a function of current and gap:
:class:`ForceTable` hands it over as a flat array, the closed form of the
inverse-square law or, for a tabulated force map, a bicubic Hermite table on
a uniform grid sampled from the map's own bicubic spline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.interpolate import RectBivariateSpline

from .. import _force as DF
from ..errors import ParameterError
from ..magnet import ForceLaw, InverseSquareLaw, TabulatedForceMap

__all__ = ["CoilModel", "ForceTable"]

Actuator = Literal["coil", "ideal"]


@dataclass(frozen=True)
class CoilModel:
    """One coil and its driver (both coils are alike); SI units."""

    R: float = 0.5
    L_leak: float = 0.2e-3
    L_c: float = 2.0e-6
    L_g0: float = 1.0e-3
    V: float = 12.0
    band: float = 0.25
    outer_band: float = 0.5

    def __post_init__(self) -> None:
        for name in ("R", "V", "band", "outer_band"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"coil.{name} = {value:g}: expected a finite number > 0")
        for name in ("L_leak", "L_c", "L_g0"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"coil.{name} = {value:g}: expected a finite number >= 0")
        if self.outer_band <= self.band:
            raise ParameterError(
                f"coil.outer_band = {self.outer_band:g} A must exceed coil.band = "
                f"{self.band:g} A")
        if self.L_leak == 0 and (self.L_c == 0 or self.L_g0 == 0):
            raise ParameterError("coil.L_leak = 0 needs positive L_c and L_g0")

    @classmethod
    def from_params(cls, params) -> CoilModel:
        c = params.coil
        return cls(c["R"], c["L_leak"], c["L_c"], c["L_g0"], c["V"], c["band"],
                   c["outer_band"])

    def inductance(self, g: np.ndarray | float) -> np.ndarray:
        return self.L_leak + self.L_c / (np.asarray(g, dtype=float) + self.L_g0)

    def rise_time(self, current: float, g: float) -> float:
        """Time to raise the current from 0 to ``current`` at a fixed gap (full supply)."""
        L = float(self.inductance(g))
        ratio = current * self.R / self.V
        return math.inf if ratio >= 1 else -L / self.R * math.log1p(-ratio)


@dataclass(frozen=True)
class ForceTable:
    """``F(i, g)`` of one magnet for the digital kernel (see ``_force.force_ig``).

    Layout: code 0, the inverse-square law as the unit-current
    :class:`~emva.magnet.GapCurve` (``F = i^2 c(g)``); code 2, ``[2, i0, di,
    ni, g0, dg, ng]`` then, per node ``(p, q)`` of the ``(ni + 1) x (ng + 1)``
    grid, ``F, di dF/di, dg dF/dg, di dg d2F/didg``.
    """

    data: np.ndarray

    @classmethod
    def from_law(cls, law: ForceLaw, n_i: int = 96, n_g: int = 160) -> ForceTable:
        if isinstance(law, InverseSquareLaw):
            return cls(law.gap_curve(1.0).data.astype(float))
        if isinstance(law, TabulatedForceMap):
            return cls.from_map(law.currents, law.gaps, law.forces, n_i, n_g)
        raise ParameterError(f"unsupported force law {type(law).__name__} for the digital loop")

    @classmethod
    def from_map(cls, currents: np.ndarray, gaps: np.ndarray, forces: np.ndarray,
                 n_i: int = 96, n_g: int = 160) -> ForceTable:
        """Bicubic Hermite table sampled from the map's interpolating bicubic spline."""
        spline = RectBivariateSpline(currents, gaps, forces, kx=3, ky=3)
        i = np.linspace(currents[0], currents[-1], n_i + 1)
        g = np.linspace(gaps[0], gaps[-1], n_g + 1)
        di, dg = i[1] - i[0], g[1] - g[0]
        node = np.empty((n_i + 1, n_g + 1, 4))
        node[..., 0] = spline(i, g)
        node[..., 1] = spline(i, g, dx=1) * di
        node[..., 2] = spline(i, g, dy=1) * dg
        node[..., 3] = spline(i, g, dx=1, dy=1) * di * dg
        head = [DF.FORCE_BICUBIC, i[0], di, float(n_i), g[0], dg, float(n_g)]
        return cls(np.concatenate([head, node.ravel()]))

    def force(self, i: np.ndarray | float, g: np.ndarray | float) -> np.ndarray:
        i_b, g_b = np.broadcast_arrays(np.asarray(i, dtype=float), np.asarray(g, dtype=float))
        out = np.array([DF.force_ig(self.data, a, b) for a, b in zip(i_b.ravel(), g_b.ravel(),
                                                                      strict=True)])
        return out.reshape(i_b.shape)

    def current(self, f: np.ndarray | float, g: np.ndarray | float) -> np.ndarray:
        f_b, g_b = np.broadcast_arrays(np.asarray(f, dtype=float), np.asarray(g, dtype=float))
        out = np.array([DF.current_for(self.data, a, b) for a, b in zip(f_b.ravel(), g_b.ravel(),
                                                                         strict=True)])
        return out.reshape(f_b.shape)
