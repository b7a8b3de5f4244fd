"""Brute-force classification of one gain by simulation alone.

The independent judge of the regions: at gain ``K`` the closed loop is
simulated from three starts and the attractors they reach are read off the
event log, without the return map, the continuation or any landmark.

1. *Rest*: released at rest at ``x0 + 1 nm``; the equilibrium set is stable
   when the armature stays (or when an orbit from a stop ends at rest).
2. *From each stop*: released at rest on the stop and simulated for
   ``horizon`` seconds. It ends at rest (``none``), keeps impacting in the
   last ``window`` periods (``impacting``), or turns without impacts
   (``cycle``).
3. *Settled*: a cycle counts only when the largest turning point of the last
   window is within ``settle`` (relative amplitude) of the window before it;
   likewise an impacting motion must impact in both windows. Near a fold, or
   for a valve without damping, the transient outlives any horizon (the ghost
   of the cycle): such a cell is reported as not settled rather than guessed.

The region's name is that of :data:`emva.bifurcation.scenario.REGION_NAMES`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import EmvaInputError
from ..params import Params
from ..simulate import Plant, SimulationOptions, simulate
from ._model import gain_law, natural_period
from .scenario import region_name

__all__ = ["BruteOptions", "CellClass", "classify_gain"]


@dataclass(frozen=True)
class BruteOptions:
    """Horizon (s), comparison window (periods) and settling tolerance."""

    horizon: float = 1.0
    window: int = 12
    settle: float = 2e-3
    saturate: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.horizon) and self.horizon > 0):
            raise EmvaInputError(f"brute-force horizon {self.horizon:g} s: expected > 0")
        if self.window < 1 or not self.settle > 0:
            raise EmvaInputError("brute-force window must be >= 1 period and settle > 0")


@dataclass(frozen=True)
class CellClass:
    """What the simulator reaches at gain ``K``: ``rest`` (the set is stable),
    ``outer`` per stop (``none``, ``cycle``, ``impacting``), ``settled``."""

    K: float
    rest: bool
    outer: tuple[str, str]
    settled: bool

    @property
    def cycle(self) -> bool:
        return "cycle" in self.outer

    @property
    def impacting(self) -> bool:
        return "impacting" in self.outer

    @property
    def region(self) -> str:
        return region_name(self.rest, self.cycle, self.impacting)

    def to_dict(self) -> dict:
        return {"K": self.K, "rest": self.rest, "outer": list(self.outer),
                "settled": self.settled, "region": self.region}


_OPTS = SimulationOptions(max_events=200_000)


def _from_stop(params: Params, plant: Plant, K: float, x: float, opts: BruteOptions
               ) -> tuple[str, bool]:
    traj = simulate(params, gain_law(K, opts.saturate), x_init=x, t_end=opts.horizon,
                    plant=plant, options=_OPTS)
    if traj.status in ("rest", "held"):
        return "none", True
    T = natural_period(params)
    t1 = opts.horizon - opts.window * T
    t0 = opts.horizon - 2 * opts.window * T
    ev = traj.events
    imp = ev.of_kind("impact")
    late, before = np.count_nonzero(imp.t >= t1), np.count_nonzero((imp.t >= t0) & (imp.t < t1))
    if late:
        return "impacting", bool(before)
    turns = ev.of_kind("turn")
    amp = np.abs(turns.x - params.x0)
    a1, a0 = amp[turns.t >= t1], amp[(turns.t >= t0) & (turns.t < t1)]
    if a1.size == 0 or a0.size == 0:
        return "none", False
    settled = abs(a1.max() - a0.max()) <= opts.settle * max(a1.max(), 1e-12)
    return "cycle", bool(settled)


def classify_gain(params: Params, K: float, *, plant: Plant | None = None,
                  options: BruteOptions | None = None) -> CellClass:
    """Classify gain ``K`` by simulation (see the module)."""
    opts = options or BruteOptions()
    plant = plant or Plant.from_params(params)
    x0 = params.x0
    start = x0 + 1e-9
    rest_run = simulate(params, gain_law(K, opts.saturate), x_init=start, t_end=0.05,
                        plant=plant, options=_OPTS)
    rest = rest_run.status in ("rest", "held") and rest_run.final["x"] == start
    outer, settled = [], True
    for stop in (params["plant.x_max"], params["plant.x_min"]):
        kind, ok = _from_stop(params, plant, K, stop, opts)
        outer.append(kind)
        settled = settled and ok
    # an orbit from a stop that ends at rest also shows a stable set
    rest = rest or ("none" in outer and settled)
    return CellClass(float(K), bool(rest), (outer[0], outer[1]), bool(settled))
