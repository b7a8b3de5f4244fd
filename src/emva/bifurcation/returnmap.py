"""The scalar return map of the closed loop on a zero-velocity section.

The section ``Σ+ = {v = 0, x > x0}`` (``side = +1``) holds the turning
points of the opening stroke; ``Σ- = {v = 0, x < x0}`` (``side = -1``) those
of the closing stroke. ``P(x)`` is the position of the next return to the
same section after one full oscillation: the orbit is released at rest at
``x`` and its second zero-velocity point is read off the simulator's event
log. ``P`` is not defined when the orbit sticks on the way (it ends in the
equilibrium set) or hits a stop (the section then misses the impacting
orbit); :class:`ReturnPoint` says which.

A cycle is a root of ``P(x) - x``, stable when ``|P'(x)| < 1``, and a fold
of cycles is where ``P' = 1``. Derivatives are central finite
differences of the simulated map, which is accurate to about ``1e-12`` m
with :data:`MAP_OPTIONS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..params import Params
from ..simulate import Plant, SimulationOptions, simulate
from ._model import gain_law, natural_period

__all__ = ["MAP_OPTIONS", "Crossing", "Linearization", "ReturnMap", "ReturnPoint"]

#: Tight tolerances for the map: its finite differences need the accuracy.
MAP_OPTIONS = SimulationOptions(rtol=1e-11, atol_x=1e-14, atol_v=1e-11, max_events=256)

_ZERO_VELOCITY = ("turn", "stick", "rest_on_stop")


@dataclass(frozen=True)
class Crossing:
    """The next zero-velocity point of an orbit, or why there is none.

    ``kind``: ``turn`` (v = 0, motion goes on), ``stick`` (it stays there),
    ``impact`` (it hit a stop first; ``x`` is the stop), ``none`` (nothing
    within the horizon).
    """

    kind: str
    x: float
    t: float


@dataclass(frozen=True)
class ReturnPoint:
    """One evaluation of the map: the half-way and the full return."""

    x_start: float
    K: float
    half: Crossing
    full: Crossing

    @property
    def defined(self) -> bool:
        return self.half.kind == "turn" and self.full.kind in ("turn", "stick")

    @property
    def x(self) -> float:
        """``P(x_start)``, or NaN when the map is not defined."""
        return self.full.x if self.defined else math.nan

    @property
    def period(self) -> float:
        return self.full.t if self.defined else math.nan


@dataclass(frozen=True)
class Linearization:
    """``P`` and its partial derivatives at ``(x, K)``."""

    x: float
    K: float
    P: float
    P_x: float
    P_K: float
    point: ReturnPoint

    @property
    def defined(self) -> bool:
        return not (math.isnan(self.P) or math.isnan(self.P_x) or math.isnan(self.P_K))


@dataclass(frozen=True)
class ReturnMap:
    """``P(x; K)`` on ``Σ+`` (``side = 1``) or ``Σ-`` (``side = -1``).

    ``saturate`` applies the coil bounds of eq. (17); ``options`` are the
    simulator's tolerances.
    """

    params: Params
    side: int = 1
    saturate: bool = True
    options: SimulationOptions = MAP_OPTIONS
    plant: Plant | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.side not in (1, -1):
            raise ValueError("side must be +1 (x > x0) or -1 (x < x0)")
        if self.plant is None:
            object.__setattr__(self, "plant", Plant.from_params(self.params))

    @property
    def x0(self) -> float:
        return self.params.x0

    def evaluate(self, x: float, K: float) -> ReturnPoint:
        """Release at rest at ``x`` and follow the orbit for one oscillation."""
        lo, hi = self.params["plant.x_min"], self.params["plant.x_max"]
        x = float(x)
        if not lo <= x <= hi:  # beyond a stop: as if the orbit had hit it
            beyond = Crossing("impact", hi if x > hi else lo, 0.0)
            return ReturnPoint(x, float(K), beyond, Crossing("none", math.nan, math.nan))
        horizon = 2.5 * natural_period(self.params)
        for _ in range(3):
            traj = simulate(self.params, gain_law(K, self.saturate), x_init=x, t_end=horizon,
                            plant=self.plant, options=self.options)
            found = _crossings(traj.events, 2)
            if len(found) == 2 or found and found[-1].kind != "turn" or traj.status != "completed":
                break
            horizon *= 4.0
        none = Crossing("none", math.nan, math.nan)
        half = found[0] if found else none
        full = found[1] if len(found) > 1 else none
        if half.kind != "turn":
            full = none
        return ReturnPoint(x, float(K), half, full)

    def __call__(self, x: float, K: float) -> float:
        return self.evaluate(x, K).x

    def linearize(self, x: float, K: float, *, hx: float = 2e-8, hK: float = 1e-5
                  ) -> Linearization:
        """``P``, ``dP/dx`` and ``dP/dK`` by central differences (one-sided at
        the edge of the domain)."""
        point = self.evaluate(x, K)
        p0 = point.x
        P_x = _difference(p0, self(x + hx, K), self(x - hx, K), hx)
        # gains are >= 0: at the lower end of the range the difference is one-sided
        below = self(x, K - hK) if K - hK >= 0.0 else math.nan
        P_K = _difference(p0, self(x, K + hK), below, hK)
        return Linearization(x, float(K), p0, P_x, P_K, point)


def _difference(f0: float, fp: float, fm: float, h: float) -> float:
    """Central difference; one-sided where the map is defined on one side only
    (next to the equilibrium set or a stop); NaN when neither side is."""
    if not (math.isnan(fp) or math.isnan(fm)):
        return (fp - fm) / (2 * h)
    if math.isnan(f0):
        return math.nan
    if not math.isnan(fp):
        return (fp - f0) / h
    if not math.isnan(fm):
        return (f0 - fm) / h
    return math.nan


def _crossings(events, wanted: int) -> list[Crossing]:
    out: list[Crossing] = []
    for kind, t, x in zip(events.kind, events.t, events.x, strict=True):
        if t == 0.0 and kind in ("start", "slip"):
            continue
        if kind in _ZERO_VELOCITY:
            out.append(Crossing("stick" if kind != "turn" else "turn", float(x), float(t)))
            if kind != "turn":
                break
        elif kind == "impact":
            out.append(Crossing("impact", float(x), float(t)))
            break
        if len(out) >= wanted:
            break
    return out
