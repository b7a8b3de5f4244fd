"""Brute-force bifurcation sweeps: the paper's way of drawing Fig. 7.

For each gain on a grid the closed loop is simulated from where the run at
the previous gain ended (state continuation), for ``transient`` seconds plus
a window long enough for ``samples`` Poincaré points of a non-impacting
cycle; the last ``samples`` points of the section ``{v = 0} or {impact}``
after the transient are kept (turning points and impacts, as in §V-A). A run
that ends at rest gives one ``rest`` row.

Forward sweeps raise ``K`` from the release state ``(x0, 0)``; backward sweeps
lower it from near the closed position ``(1 mm, 0)`` as in the paper's
experiment. **Perturbation:** the simulator is deterministic and keeps an
armature resting exactly at the unstable equilibrium (``x = x0``, ``K > Fs``)
there for ever; a forward sweep past the Hopf point therefore starts such a
run from ``x0 + perturbation`` (default 1 nm, far below any sensor noise), as
the slightest noise would.

Near a fold the approach to a cycle is very slow (its ghost): points of a
finite transient can show a cycle that no longer exists; the return map
(:mod:`.continuation`) is the judge there.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..errors import EmvaInputError
from ..params import Params
from ..runner import Runner, serial
from ..simulate import Plant, SimulationOptions, simulate
from ._model import gain_law, natural_period, with_imax
from .equilibria import equilibrium_set
from .table import PoincareTable

__all__ = ["ChainResult", "DIRECTIONS", "SweepOptions", "SweepResult", "run_chain", "sweep"]

DIRECTIONS = ("forward", "backward")
_SWEEP_SIM = SimulationOptions(max_events=20_000)


@dataclass(frozen=True)
class SweepOptions:
    """Grid and sampling of a brute-force sweep (SI units)."""

    kmin: float = 0.0
    kmax: float = 30.0
    dk: float = 0.05
    transient: float = 0.3
    samples: int = 40
    perturbation: float = 1e-9
    backward_start: tuple[float, float] = (1e-3, 0.0)
    saturate: bool = True

    def __post_init__(self) -> None:
        for name in ("kmin", "kmax", "dk", "transient", "perturbation"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0:
                raise EmvaInputError(f"--{name} {value:g}: expected a finite number >= 0")
        if self.dk <= 0:
            raise EmvaInputError(f"--dk {self.dk:g}: expected a step > 0 N")
        if self.kmax < self.kmin:
            raise EmvaInputError(f"--kmax {self.kmax:g} is below --kmin {self.kmin:g}")
        if self.samples < 1:
            raise EmvaInputError(f"--samples {self.samples}: expected at least 1")

    def gains(self, direction: str = "forward") -> np.ndarray:
        n = int(math.floor((self.kmax - self.kmin) / self.dk + 1e-9)) + 1
        grid = np.round(self.kmin + self.dk * np.arange(n), 10)
        if direction == "forward":
            return grid
        if direction == "backward":
            return grid[::-1].copy()
        raise EmvaInputError(f"--direction {direction!r}: expected forward, backward or both")

    def window(self, params: Params) -> float:
        """Sampling time after the transient: enough for ``samples`` turns."""
        return (0.5 * self.samples + 2.0) * natural_period(params)


@dataclass(frozen=True)
class ChainResult:
    """One sweep in one direction at one current limit."""

    imax: float
    direction: str
    table: PoincareTable
    statuses: dict
    runs: int
    perturbed: tuple[float, ...]
    wall_time: float


def _start(params: Params, direction: str, opts: SweepOptions) -> tuple[float, float]:
    if direction == "forward":
        return params.x0, 0.0
    return opts.backward_start


def run_chain(params: Params, direction: str, options: SweepOptions | None = None,
              imax: float | None = None) -> ChainResult:
    """Sweep the gain one way with state continuation (see the module)."""
    opts = options or SweepOptions()
    params = with_imax(params, imax)
    imax = params["magnet.Imax"]
    plant = Plant.from_params(params)
    gains = opts.gains(direction)
    t_end = opts.transient + opts.window(params)
    x, v = _start(params, direction, opts)
    rows: list[tuple] = []
    statuses: dict[str, int] = {}
    perturbed: list[float] = []
    started = time.perf_counter()
    for K in gains:
        K = float(K)
        if v == 0.0:
            eq = equilibrium_set(params, K, plant=plant, saturate=opts.saturate)
            if not eq.stable and x == eq.unstable:
                x = x + opts.perturbation
                perturbed.append(K)
        traj = simulate(params, gain_law(K, opts.saturate), x_init=x, v_init=v, t_end=t_end,
                        plant=plant, options=_SWEEP_SIM)
        statuses[traj.status] = statuses.get(traj.status, 0) + 1
        rows.extend(_section_rows(traj, imax, direction, K, opts))
        x, v = traj.final["x"], traj.final["v"]
    return ChainResult(imax, direction, PoincareTable.from_rows(rows), statuses, len(gains),
                       tuple(perturbed), time.perf_counter() - started)


def _section_rows(traj, imax: float, direction: str, K: float, opts: SweepOptions) -> list:
    if traj.status in ("rest", "held"):
        f = traj.final
        return [(imax, direction, K, "rest", f["x"], 0.0, f["t"])]
    ev = traj.events.of_kind("turn", "impact")
    keep = ev.t >= opts.transient
    t, x, v = ev.t[keep][-opts.samples:], ev.x[keep][-opts.samples:], ev.v[keep][-opts.samples:]
    kinds = np.asarray(ev.kind, dtype=object)[keep][-opts.samples:]
    return [(imax, direction, K, str(k), float(xx), float(vv), float(tt))
            for k, xx, vv, tt in zip(kinds, x, v, t, strict=True)]


@dataclass(frozen=True)
class SweepResult:
    """All chains of a sweep; ``table`` is their tidy concatenation."""

    chains: tuple[ChainResult, ...]
    options: SweepOptions

    @property
    def table(self) -> PoincareTable:
        return PoincareTable.concat(c.table for c in self.chains)

    @property
    def runs(self) -> int:
        return sum(c.runs for c in self.chains)

    def chain(self, imax: float, direction: str) -> ChainResult:
        for c in self.chains:
            if c.imax == imax and c.direction == direction:
                return c
        raise KeyError((imax, direction))

    def write(self, path):
        return self.table.write(path)

    def plot(self, path=None):
        from ..plotting.bifurcation import plot_sweep

        return plot_sweep(self, path)


def _chain_task(task: tuple) -> ChainResult:
    params, direction, options, imax = task
    return run_chain(params, direction, options, imax)


def sweep(params: Params, *, imax: list[float] | None = None,
          directions: tuple[str, ...] = DIRECTIONS, options: SweepOptions | None = None,
          runner: Runner | None = None) -> SweepResult:
    """Forward and/or backward sweeps at each current limit, chains in parallel."""
    opts = options or SweepOptions()
    for d in directions:
        opts.gains(d)  # validates the direction
    imaxes = [params["magnet.Imax"]] if not imax else [float(i) for i in imax]
    tasks = [(params, d, opts, i) for i in imaxes for d in directions]
    chains = serial(runner).map(_chain_task, tasks, stage="sweeps")
    return SweepResult(tuple(chains), replace(opts))
