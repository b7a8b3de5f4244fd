"""Force laws of one magnet, ``F(i, g)``, and their inverse in the current.

Two laws share one interface (:class:`ForceLaw`):

* :class:`InverseSquareLaw` -- ``F = a i^2 / (g + g0)^2``, the default;
* :class:`TabulatedForceMap` -- a force map ``F(i, g)`` on a grid (FEM or
  bench data) read from a CSV file, interpolated by bicubic splines.

The simulator needs, for a fixed current, the force as a smooth function of
the gap (the current-limited bounds of eq. (2), the catching force). Each law
hands that over as a :class:`GapCurve`, a flat array the compiled kernel
evaluates (closed form for the inverse-square law, a uniform cubic spline for
a table).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from .errors import DataFileError

__all__ = [
    "CurrentSplit",
    "ForceLaw",
    "GapCurve",
    "InverseSquareLaw",
    "TabulatedForceMap",
    "coil_currents",
    "force_law_from_params",
]

CURVE_CLOSED_FORM = 0.0
CURVE_SPLINE = 1.0


@dataclass(frozen=True)
class GapCurve:
    """Force of one magnet at a fixed current as a function of its gap.

    ``data`` layout (read by the kernel): ``[code, c, g0, g_start, dg, n,
    coefficients...]``. Code 0: ``c / (g + g0)^2``. Code 1: a cubic spline on
    ``n`` uniform intervals from ``g_start`` with step ``dg``; coefficients
    are 4 per interval, highest power first; outside the grid the end
    polynomials extend.
    """

    data: np.ndarray

    def __call__(self, g: np.ndarray | float) -> np.ndarray:
        from ._curve import curve_eval_array

        return curve_eval_array(self.data, np.atleast_1d(np.asarray(g, dtype=float)))


class ForceLaw(Protocol):
    """Interface of a magnet force law (SI units, ``i >= 0``, ``g > 0``)."""

    def force(self, i: np.ndarray | float, g: np.ndarray | float) -> np.ndarray: ...

    def current(self, force: np.ndarray | float, g: np.ndarray | float) -> np.ndarray:
        """Current giving ``force`` at gap ``g`` (may exceed any limit)."""
        ...

    def gap_curve(self, i: float, g_range: tuple[float, float]) -> GapCurve: ...


@dataclass(frozen=True)
class InverseSquareLaw:
    """``F(i, g) = a i^2 / (g + g0)^2``."""

    a: float
    g0: float

    def force(self, i, g):
        i = np.asarray(i, dtype=float)
        g = np.asarray(g, dtype=float)
        return self.a * i * i / (g + self.g0) ** 2

    def current(self, force, g):
        force = np.maximum(np.asarray(force, dtype=float), 0.0)
        g = np.asarray(g, dtype=float)
        return (g + self.g0) * np.sqrt(force / self.a)

    def gap_curve(self, i, g_range=(0.0, 1.0)):
        return GapCurve(np.array([CURVE_CLOSED_FORM, self.a * i * i, self.g0, 0.0, 0.0, 0.0]))


class TabulatedForceMap:
    """Force map ``F(i, g)`` on a full grid, from a CSV file.

    The CSV has a header ``i,g,F`` (A, m, N) and one row per grid node; at
    least 4 distinct currents and 4 distinct gaps; the force must not
    decrease with the current at any gap (so the inversion is unique).
    """

    def __init__(self, currents: np.ndarray, gaps: np.ndarray, forces: np.ndarray,
                 source: str = "<array>"):
        self.currents = np.asarray(currents, dtype=float)
        self.gaps = np.asarray(gaps, dtype=float)
        self.forces = np.asarray(forces, dtype=float)
        self.source = source
        if self.forces.shape != (self.currents.size, self.gaps.size):
            raise DataFileError(f"{source}: force grid shape does not match the axes")
        if np.any(np.diff(self.forces, axis=0) < 0):
            raise DataFileError(
                f"{source}: the force decreases with the current somewhere; "
                f"a force map must be non-decreasing in i at every gap")
        from scipy.interpolate import RectBivariateSpline  # loaded when a map is used
        self._spline = RectBivariateSpline(self.currents, self.gaps, self.forces, kx=3, ky=3)

    @classmethod
    def from_csv(cls, path: str | Path) -> TabulatedForceMap:
        path = Path(path)
        try:
            with path.open(newline="", encoding="utf-8") as fh:
                rows = list(csv.DictReader(fh))
        except (OSError, UnicodeDecodeError, csv.Error) as exc:
            raise DataFileError(f"{path}: cannot read the force map ({exc})") from None
        if not rows or not {"i", "g", "F"} <= set(rows[0]):
            raise DataFileError(f"{path}: a force map needs the header line i,g,F (A, m, N)")
        try:
            data = np.array([[float(r["i"]), float(r["g"]), float(r["F"])] for r in rows])
        except (TypeError, ValueError):
            raise DataFileError(f"{path}: every row needs numbers in i, g and F") from None
        if not np.all(np.isfinite(data)):
            raise DataFileError(f"{path}: the force map holds a non-finite value")
        i_axis, g_axis = np.unique(data[:, 0]), np.unique(data[:, 1])
        if i_axis.size < 4 or g_axis.size < 4:
            raise DataFileError(f"{path}: need at least 4 currents and 4 gaps on the grid")
        if g_axis[0] <= 0 or g_axis[-1] > 0.1:
            raise DataFileError(
                f"{path}: gaps must lie in (0, 0.1] m (did you give millimetres?)")
        if i_axis[0] < 0:
            raise DataFileError(f"{path}: currents must be >= 0 A")
        if data.shape[0] != i_axis.size * g_axis.size:
            raise DataFileError(
                f"{path}: the nodes do not form a full grid ({i_axis.size} currents x "
                f"{g_axis.size} gaps needs {i_axis.size * g_axis.size} rows)")
        grid = np.full((i_axis.size, g_axis.size), np.nan)
        grid[np.searchsorted(i_axis, data[:, 0]), np.searchsorted(g_axis, data[:, 1])] = data[:, 2]
        if np.isnan(grid).any():
            raise DataFileError(f"{path}: a grid node appears twice and another is missing")
        return cls(i_axis, g_axis, grid, source=str(path))

    def force(self, i, g):
        i = np.asarray(i, dtype=float)
        g = np.asarray(g, dtype=float)
        i_b, g_b = np.broadcast_arrays(i, g)
        out = self._spline.ev(i_b.ravel(), g_b.ravel()).reshape(i_b.shape)
        return np.maximum(out, 0.0)

    def current(self, force, g):
        from scipy.optimize import brentq  # loaded when a map is used

        force = np.asarray(force, dtype=float)
        g = np.asarray(g, dtype=float)
        f_b, g_b = np.broadcast_arrays(force, g)
        out = np.empty(f_b.shape)
        i_hi = self.currents[-1]
        for idx in np.ndindex(f_b.shape):
            f, gg = float(f_b[idx]), float(g_b[idx])
            if f <= 0.0:
                out[idx] = 0.0
                continue
            top = float(self._spline.ev(i_hi, gg))
            if f >= top:  # beyond the table: extrapolate with F ~ i^2
                out[idx] = i_hi * np.sqrt(f / top) if top > 0 else np.inf
                continue
            out[idx] = brentq(lambda i, f=f, gg=gg: float(self._spline.ev(i, gg)) - f,
                              self.currents[0], i_hi, xtol=1e-14, rtol=1e-15)
        return out

    def gap_curve(self, i, g_range):
        g_lo, g_hi = float(min(g_range[0], self.gaps[0])), float(max(g_range[1], self.gaps[-1]))
        n = 512
        g = np.linspace(g_lo, g_hi, n + 1)
        from scipy.interpolate import CubicSpline  # loaded when a map is used
        spline = CubicSpline(g, self.force(np.full_like(g, i), g))
        coef = spline.c.T.ravel()  # (n, 4), highest power first
        head = [CURVE_SPLINE, 0.0, 0.0, g_lo, (g_hi - g_lo) / n, float(n)]
        return GapCurve(np.concatenate([head, coef]))


def force_law_from_params(params) -> ForceLaw:
    """The force law a parameter set declares."""
    if params["magnet.law"] == "inverse_square":
        return InverseSquareLaw(params["magnet.a"], params["magnet.g0"])
    return TabulatedForceMap.from_csv(params.table_path())


@dataclass(frozen=True)
class CurrentSplit:
    """Coil currents that realise a net force ``u`` (eq. (2))."""

    i_upper: np.ndarray
    i_lower: np.ndarray
    saturated: np.ndarray  # True where the needed current exceeds Imax

    @property
    def any_saturated(self) -> bool:
        return bool(np.any(self.saturated))


def coil_currents(law: ForceLaw, u, x, xM: float, imax: float, rtol: float = 1e-9) -> CurrentSplit:
    """Force-to-current inversion: one coil pulls, the other is off.

    ``u > 0`` (opening) is produced by the lower coil at gap ``xM - x``,
    ``u < 0`` by the upper coil at gap ``x``. A current above ``imax`` by more
    than ``rtol`` relative is reported as saturated.
    """
    u = np.atleast_1d(np.asarray(u, dtype=float))
    x = np.broadcast_to(np.asarray(x, dtype=float), u.shape)
    i_lower = np.where(u > 0, law.current(np.maximum(u, 0.0), xM - x), 0.0)
    i_upper = np.where(u < 0, law.current(np.maximum(-u, 0.0), x), 0.0)
    limit = imax * (1.0 + rtol)
    saturated = (i_lower > limit) | (i_upper > limit)
    return CurrentSplit(i_upper=i_upper, i_lower=i_lower, saturated=saturated)
