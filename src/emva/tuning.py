"""Tuning the key-on gain (Section V-B, Table IV of the paper).

For each current limit ``Imax`` the admissible gains are those for which the
key-on manoeuvre meets the specification (8) -- entry into ``Omega`` with
``t_n <= t_k <= t_max`` and coil currents within ``Imax`` -- and which keep
the valve out of the high-energy impacting regime. The paper discards large
gains "to reduce the control effort and avoid the high energy impacting
zone"; here that limit is explicit (:class:`ImpactLimit`): if the catch
failed and the key-on law kept running, the valve would settle on its
closed-loop attractor; above the grazing gain that attractor hits the stops,
and the kinetic energy of those impacts, as a fraction of ``E*`` (the energy
stored in the springs at a stop), must stay below ``energy_fraction``.

The interval ends are located by bisection to ``tol`` (default 0.01 N) after
a coarse scan brackets them.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .control import KeyOnLaw
from .errors import ParameterError
from .keyon import keyon
from .params import Params
from .runner import Runner, serial
from .simulate import Plant, simulate

__all__ = ["GainInterval", "ImpactLimit", "TuningResult", "attractor_impact_speed", "tune"]


@dataclass(frozen=True)
class ImpactLimit:
    """Upper limit on the gain: impacts of the uncaught closed loop.

    ``energy_fraction``: largest kinetic energy of a steady impact as a
    fraction of ``E* = k (x_stop - x0)^2 / 2``. The default 0.05 (5 %, about
    0.59 m/s in the preset) keeps the valve just past the grazing
    bifurcation: an impact at that speed with ``r = 0.5`` dissipates under
    4 % of the stored energy, whereas deep in region IV (K = 30 N) impacts
    carry 14 % and grow with K. ``transient`` and ``window`` (s) set how long
    the attractor is approached and then observed.
    """

    energy_fraction: float = 0.05
    transient: float = 0.4
    window: float = 0.2

    def __post_init__(self) -> None:
        if not (math.isfinite(self.energy_fraction) and 0 < self.energy_fraction < 1):
            raise ParameterError(
                f"--impact-energy {self.energy_fraction:g}: expected a fraction in (0, 1)")

    def speed_limit(self, params: Params) -> float:
        e_star = 0.5 * params["plant.k"] * (params["plant.x_max"] - params.x0) ** 2
        return math.sqrt(2.0 * self.energy_fraction * e_star / params["plant.m"])


def attractor_impact_speed(params: Params, K: float, limit: ImpactLimit = ImpactLimit(),
                           plant: Plant | None = None) -> float:
    """Largest impact speed on the attractor reached from the key-on start."""
    law = KeyOnLaw.from_params(params, K=K)
    traj = simulate(params, law, t_end=limit.transient + limit.window, plant=plant)
    imp = traj.events.of_kind("impact")
    late = np.abs(imp.v[imp.t >= limit.transient])
    return float(late.max()) if late.size else 0.0


@dataclass(frozen=True)
class GainInterval:
    """Admissible gains ``[k_min, k_max]`` for one ``Imax`` (empty: NaN)."""

    imax: float
    k_min: float
    k_max: float
    limited_by: str  # what sets k_max: "impact_energy", "specification", "search_range"
    k_min_bracket: tuple[float, float]
    k_max_bracket: tuple[float, float]

    @property
    def empty(self) -> bool:
        return not (self.k_min <= self.k_max)

    def to_dict(self) -> dict:
        return {"imax": self.imax, "k_min": self.k_min, "k_max": self.k_max,
                "limited_by": self.limited_by, "k_min_bracket": list(self.k_min_bracket),
                "k_max_bracket": list(self.k_max_bracket)}


@dataclass(frozen=True)
class TuningResult:
    """Table IV: admissible interval per ``Imax``, and the common interval."""

    intervals: list[GainInterval]
    common: tuple[float, float] | None
    gains: np.ndarray  # grid of the t_k curves
    t_k: dict[float, np.ndarray]  # imax -> t_k on the grid (NaN: no entry)
    impact_speed: dict[float, np.ndarray]
    t_max: float
    t_n: float
    limit: ImpactLimit
    speed_limit: float
    target: str
    settings: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        common = None if self.common is None else {"k_min": self.common[0],
                                                   "k_max": self.common[1]}
        return {"intervals": [i.to_dict() for i in self.intervals], "common": common,
                "t_max": self.t_max, "t_n": self.t_n, "target": self.target,
                "impact_energy_fraction": self.limit.energy_fraction,
                "impact_speed_limit": self.speed_limit,
                "curves": {"K": self.gains.tolist(),
                           "t_k": {str(k): v.tolist() for k, v in self.t_k.items()},
                           "impact_speed": {str(k): v.tolist()
                                            for k, v in self.impact_speed.items()}}}

    def to_csv(self, path: str | Path) -> None:
        with Path(path).open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["imax", "k_min", "k_max", "limited_by"])
            for i in self.intervals:
                w.writerow([i.imax, i.k_min, i.k_max, i.limited_by])

    def plot(self, path=None):
        from .plotting.tuning import plot_tuning

        return plot_tuning(self, path)


def _meets_spec(params: Params, K: float, target: str, plant: Plant) -> tuple[bool, float]:
    r = keyon(params, K, target=target, catch=False, samples=2, keep_trajectory=False,
              t_end=1.05 * params["target.t_max"], plant=plant)
    return r.spec_ok, r.t_k


def _bisect(pred, lo: float, hi: float, tol: float) -> tuple[float, float]:
    """Bracket [lo, hi] with pred(lo) != pred(hi), shrunk to tol."""
    p_lo = pred(lo)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if pred(mid) == p_lo:
            lo = mid
        else:
            hi = mid
    return lo, hi


def _scan_task(args: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Specification, t_k and attractor impact speed at each gain of a chunk."""
    p, gains, target, limit = args
    plant = Plant.from_params(p)
    spec = np.zeros(gains.size, dtype=bool)
    tk = np.full(gains.size, np.nan)
    speed = np.zeros(gains.size)
    for j, K in enumerate(gains):
        spec[j], tk[j] = _meets_spec(p, float(K), target, plant)
        speed[j] = attractor_impact_speed(p, float(K), limit, plant)
    return spec, tk, speed


def _bisect_task(args: tuple) -> tuple[float, float, float]:
    """One interval end shrunk to ``tol``; with the impact speed just above it."""
    p, lo, hi, target, limit, tol = args
    plant = Plant.from_params(p)
    v_lim = limit.speed_limit(p)

    def admissible(K: float) -> bool:
        good, _ = _meets_spec(p, K, target, plant)
        return good and attractor_impact_speed(p, K, limit, plant) <= v_lim

    lo, hi = _bisect(admissible, lo, hi, tol)
    return lo, hi, attractor_impact_speed(p, hi, limit, plant)


#: gains per scan task (a few tens of milliseconds of work each)
_SCAN_CHUNK = 8


def tune(
    params: Params,
    imax: Sequence[float] = (12.0, 14.0, 16.0, 18.0, 20.0),
    *,
    t_max: float | None = None,
    target: str | None = None,
    k_range: tuple[float, float] = (14.0, 32.0),
    dk: float = 0.5,
    tol: float = 0.01,
    limit: ImpactLimit = ImpactLimit(),
    runner: Runner | None = None,
) -> TuningResult:
    """Admissible gain interval for each ``Imax`` and their intersection.

    Two stages of ``runner`` (default: here): the ``scan`` of the grid and the
    ``bisection`` of each interval end.
    """
    target = target or params["target.stop"]
    if t_max is not None:
        params = params.replace({"target.t_max": float(t_max)})
    if not (0 <= k_range[0] < k_range[1]) or dk <= 0 or tol <= 0:
        raise ParameterError("--kmin/--kmax/--dk: expected 0 <= kmin < kmax and dk > 0")
    for i in imax:
        if not (math.isfinite(i) and i > 0):
            raise ParameterError(f"--imax {i:g}: expected currents > 0 A")
    grid = np.arange(k_range[0], k_range[1] + 0.5 * dk, dk)
    runner = serial(runner)
    per_imax = [params.replace({"magnet.Imax": float(i)}) for i in imax]
    scan_jobs = [(ip, p, grid[j:j + _SCAN_CHUNK], target, limit)
                 for ip, p in enumerate(per_imax) for j in range(0, grid.size, _SCAN_CHUNK)]
    scanned = runner.map(_scan_task, [j[1:] for j in scan_jobs], stage="scan")
    spec, tk, speed = ([np.concatenate([r[n] for r, j in zip(scanned, scan_jobs, strict=True)
                                        if j[0] == ip]) for ip in range(len(per_imax))]
                       for n in range(3))
    ok = [spec[ip] & (speed[ip] <= limit.speed_limit(p)) for ip, p in enumerate(per_imax)]
    ends = []  # (imax index, which end, lo, hi)
    for ip, good in enumerate(ok):
        if not good.any():
            continue
        first = int(np.argmax(good))
        last = int(good.size - 1 - np.argmax(good[::-1]))
        if first > 0:
            ends.append((ip, "min", float(grid[first - 1]), float(grid[first])))
        if last < grid.size - 1:
            ends.append((ip, "max", float(grid[last]), float(grid[last + 1])))
    bisected = runner.map(_bisect_task, [(per_imax[ip], lo, hi, target, limit, tol)
                                         for ip, _, lo, hi in ends], stage="bisection")
    found = {(e[0], e[1]): r for e, r in zip(ends, bisected, strict=True)}
    out = []
    nan2 = (math.nan, math.nan)
    for ip, (i, p) in enumerate(zip(imax, per_imax, strict=True)):
        if not ok[ip].any():
            interval = GainInterval(float(i), math.nan, math.nan, "specification", nan2, nan2)
        else:
            g0, g1 = float(grid[0]), float(grid[-1])
            if (ip, "min") in found:
                lo, hi, _ = found[(ip, "min")]
                k_min, b_min = hi, (lo, hi)
            else:
                k_min, b_min = g0, (g0, g0)
            if (ip, "max") in found:
                lo, hi, above_speed = found[(ip, "max")]
                k_max, b_max = lo, (lo, hi)
                why = ("impact_energy" if above_speed > limit.speed_limit(p)
                       else "specification")
            else:
                k_max, b_max, why = g1, (g1, g1), "search_range"
            interval = GainInterval(float(i), k_min, k_max, why, b_min, b_max)
        out.append((interval, tk[ip], speed[ip]))
    intervals = [o[0] for o in out]
    good = [i for i in intervals if not i.empty]
    common = None
    if len(good) == len(intervals) and good:
        lo = max(i.k_min for i in good)
        hi = min(i.k_max for i in good)
        common = (lo, hi) if lo <= hi else None
    from .keyon import natural_rise_time

    return TuningResult(
        intervals=intervals, common=common, gains=grid,
        t_k={float(i): o[1] for i, o in zip(imax, out, strict=True)},
        impact_speed={float(i): o[2] for i, o in zip(imax, out, strict=True)},
        t_max=params["target.t_max"], t_n=natural_rise_time(params), limit=limit,
        speed_limit=limit.speed_limit(params), target=target,
        settings={"k_range": list(k_range), "dk": dk, "tol": tol},
    )
