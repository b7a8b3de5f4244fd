"""Phase portraits at chosen gains (Figs. 8-13): several initial conditions
each, with the exact cycles, the equilibrium set and the separatrix."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import EmvaInputError
from ..params import Params
from ..runner import Runner, serial
from ..simulate import Plant, SimulationOptions, simulate
from ._model import gain_law, natural_period
from .cycles import Cycle
from .equilibria import EquilibriumSet, equilibrium_set
from .orbits import OrbitAnalysis
from .returnmap import ReturnMap
from .separatrix import _unstable_cycle, edge_orbit

__all__ = ["PhasePortrait", "PortraitOrbit", "default_initial_conditions", "phase_portraits"]


@dataclass(frozen=True)
class PortraitOrbit:
    """One curve of a portrait: ``role`` is ``trajectory`` (from an initial
    condition), ``stable cycle``, ``unstable cycle`` or ``separatrix``."""

    role: str
    x: np.ndarray
    v: np.ndarray
    start: tuple[float, float]
    status: str = ""

    def to_dict(self) -> dict:
        return {"role": self.role, "start": list(self.start), "status": self.status,
                "end": [float(self.x[-1]), float(self.v[-1])] if self.x.size else None}


@dataclass(frozen=True)
class PhasePortrait:
    """Curves in the ``(x, v)`` plane at gain ``K`` (N)."""

    K: float
    params: Params
    orbits: tuple[PortraitOrbit, ...]
    equilibrium: EquilibriumSet
    cycles: tuple[Cycle, ...]

    def to_dict(self) -> dict:
        return {"K": self.K, "equilibrium_set": self.equilibrium.to_dict(),
                "cycles": [c.to_dict() for c in self.cycles],
                "orbits": [o.to_dict() for o in self.orbits]}

    def plot(self, path=None):
        from ..plotting.bifurcation import plot_phase_portraits

        return plot_phase_portraits([self], path)


def default_initial_conditions(params: Params) -> list[tuple[float, float]]:
    """Releases at rest on both sides of the rest position, from just outside the
    widest equilibrium set to near the stops, and the paper's ``(1 mm, 0)``."""
    x0 = params.x0
    a_lo = 0.7 * params["friction.Fs"] / params["plant.k"]
    a_hi = 0.9 * (params["plant.x_max"] - x0)
    amps = np.geomspace(a_lo, a_hi, 6)
    starts = [(x0 + a, 0.0) for a in amps[::2]] + [(x0 - a, 0.0) for a in amps[1::2]]
    starts.append((1e-3, 0.0))
    return starts


def _cycle_curve(params: Params, plant: Plant, K: float, cycle: Cycle, role: str,
                 saturate: bool) -> PortraitOrbit:
    period = cycle.period if np.isfinite(cycle.period) else natural_period(params)
    traj = simulate(params, gain_law(K, saturate), x_init=cycle.x, t_end=period,
                    t_eval=400, plant=plant)
    return PortraitOrbit(role, traj.x, traj.v, (cycle.x, 0.0), traj.status)


def _portrait_task(task: tuple) -> PhasePortrait:
    params, K, starts, t_end, samples, orbits, saturate = task
    plant = Plant.from_params(params)
    curves: list[PortraitOrbit] = []
    for x, v in starts:
        traj = simulate(params, gain_law(K, saturate), x_init=x, v_init=v, t_end=t_end,
                        t_eval=samples, plant=plant,
                        options=SimulationOptions(max_events=20_000))
        curves.append(PortraitOrbit("trajectory", traj.x, traj.v, (x, v), traj.status))
    eq = equilibrium_set(params, K, plant=plant, saturate=saturate)
    cycles: list[Cycle] = []
    if orbits is not None:
        rmap = ReturnMap(params, 1, saturate, plant=plant)
        cycles = list(orbits.stable_cycles(K))
        lm = orbits.landmarks
        fold, sliding = lm["fold"], lm["sliding"]
        if (fold.K is not None and sliding.K is not None and eq.stable
                and fold.interval[1] <= K < sliding.K):
            found = _unstable_cycle(rmap, K, eq, fold.x)
            if found is not None:
                lin = rmap.linearize(found[0], K)
                cycles.append(Cycle(K, found[0], found[1], lin.P_x, lin.point.period, 0.0))
        elif sliding.K is not None and eq.stable and K >= sliding.K:
            for side in (-1, 1):
                xs, vs = edge_orbit(params, K, side=side, saturate=saturate)
                curves.append(PortraitOrbit("separatrix", xs, vs,
                                            (float(xs[0]), float(vs[0])) if xs.size else
                                            (float("nan"), float("nan"))))
        for c in cycles:
            curves.append(_cycle_curve(params, plant, K, c, f"{c.kind} cycle", saturate))
    return PhasePortrait(float(K), params, tuple(curves), eq, tuple(cycles))


def phase_portraits(params: Params, gains, *, initial: list[tuple[float, float]] | None = None,
                    t_end: float = 0.08, samples: int = 4000,
                    orbits: OrbitAnalysis | None = None, saturate: bool = True,
                    runner: Runner | None = None) -> tuple[PhasePortrait, ...]:
    """One portrait per gain (in parallel with ``runner``); with ``orbits``
    (:func:`~emva.bifurcation.analyse_orbits`) the exact cycles and the
    separatrix are drawn too."""
    gains = [float(K) for K in gains]
    if not gains or any(not np.isfinite(K) or K < 0 for K in gains):
        raise EmvaInputError(f"--K {gains}: expected one or more gains >= 0 N")
    starts = initial or default_initial_conditions(params)
    tasks = [(params, K, starts, t_end, samples, orbits, saturate) for K in gains]
    return tuple(serial(runner).map(_portrait_task, tasks, stage="portraits"))
