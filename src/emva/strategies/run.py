"""One key-on strategy, one run: its metrics on the ideal loop or on the bench.

:func:`run_strategy` releases the valve at rest at ``x0`` under a
:class:`Strategy`, stops at the entry into ``Omega`` (the catch is the same
for every strategy and is left out) and measures: entry, ``t_k``, the
specification (8), the peak coil currents, the supply energy to the entry
(:func:`~emva.strategies.energy.keyon_supply_energy`) and the number of
strokes to the entry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control import KeyOnLaw
from ..keyon import natural_rise_time
from ..magnet import coil_currents
from ..params import Params
from ..simulate import Plant, simulate
from ..target import TargetRegion
from .energy import ENERGY_KIND, keyon_supply_energy

__all__ = ["Strategy", "StrategyRun", "run_strategy", "spec_failures", "strokes_before"]


@dataclass(frozen=True)
class Strategy:
    """A named control law at one setting (``setting`` says which, for tables)."""

    name: str
    setting: str
    law: KeyOnLaw

    def to_dict(self) -> dict:
        return {"strategy": self.name, "setting": self.setting}


@dataclass(frozen=True)
class StrategyRun:
    """Metrics of one key-on under one strategy (SI units).

    ``strokes``: motions between reversals (turning points, sticks, impacts)
    up to the entry, the entering one included; ``energy``: supply energy to
    the entry (``energy_kind`` says how it was counted; NaN without entry,
    or when not measured); ``peak_current``: the larger of the two coils'
    peaks in the key-on phase.
    """

    strategy: str
    setting: str
    simulator: str  # "ideal" or "bench"
    reached: bool
    t_k: float
    x_k: float
    v_k: float
    spec_ok: bool
    spec_failures: tuple[str, ...]
    i_upper_max: float
    i_lower_max: float
    strokes: int
    energy: float
    energy_kind: str = ENERGY_KIND

    @property
    def peak_current(self) -> float:
        return max(self.i_upper_max, self.i_lower_max)

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in (
            "strategy", "setting", "simulator", "reached", "t_k", "x_k", "v_k", "spec_ok",
            "i_upper_max", "i_lower_max", "strokes", "energy", "energy_kind")}
        out["peak_current"] = self.peak_current
        out["spec_failures"] = list(self.spec_failures)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in out.items()}


def spec_failures(params: Params, t_k: float | None, peak_current: float) -> tuple[str, ...]:
    """What of the specification (8) fails: ``t_n <= t_k <= t_max``, currents within Imax."""
    t_n, t_max, imax = natural_rise_time(params), params["target.t_max"], params["magnet.Imax"]
    out = []
    if t_k is None:
        out.append("target not reached")
    elif t_k < t_n:
        out.append(f"t_k = {t_k:.4g} s below the natural rise time {t_n:.4g} s")
    elif t_k > t_max:
        out.append(f"t_k = {t_k:.4g} s above t_max = {t_max:.4g} s")
    if peak_current > imax * (1 + 1e-9):
        out.append(f"coil current above Imax = {imax:g} A")
    return tuple(out)


def strokes_before(events, t_k: float) -> int:
    """Strokes up to ``t_k``: one more than the reversals (turn, stick, impact) before it."""
    kinds = events.kind
    return 1 + sum(1 for t, k in zip(events.t, kinds, strict=True)
                   if t < t_k and k in ("turn", "stick", "impact"))


def run_strategy(
    params: Params,
    strategy: Strategy,
    *,
    bench: bool = False,
    target: str | None = None,
    t_end: float | None = None,
    samples: int = 8001,
    chain=None,
    plant: Plant | None = None,
    measure_energy: bool = True,
) -> StrategyRun:
    """Release the valve at rest at ``x0`` under ``strategy`` until it enters ``Omega``.

    ``bench`` runs the virtual bench (the set's ``[sensor]`` and ``[coil]``,
    or ``chain``); ``t_end`` defaults to ``1.05 t_max``; ``samples`` uniform
    samples carry the energy integral (``measure_energy = False`` with
    ``samples = 2`` makes a cheap run for Monte Carlo: no energy, and on the
    ideal loop the current check relies on the saturation of every law).
    """
    region = TargetRegion.from_params(params, target)
    t_end = 1.05 * params["target.t_max"] if t_end is None else float(t_end)
    plant = plant or Plant.from_params(params)
    if bench:
        from ..digital.loop import simulate_digital

        traj = simulate_digital(params, strategy.law, chain=chain, t_end=t_end, t_eval=samples,
                                target=region, stop_at_target=True, plant=plant)
        iu, il = traj.keyon_current_max
    else:
        traj = simulate(params, strategy.law, t_end=t_end, t_eval=samples, target=region,
                        stop_at_target=True, plant=plant)
        t_stop = traj.entry.t if traj.entry is not None else t_end
        keep = traj.t <= t_stop
        split = coil_currents(plant.law, traj.u[keep], traj.x[keep], params["plant.xM"],
                              params["magnet.Imax"])
        iu = float(split.i_upper.max(initial=0.0))
        il = float(split.i_lower.max(initial=0.0))
    e = traj.entry
    t_k = e.t if e is not None else None
    energy = math.nan
    if measure_energy and e is not None:
        energy = keyon_supply_energy(params, traj, e.t, plant=plant)
    failures = spec_failures(params, t_k, max(iu, il))
    return StrategyRun(
        strategy=strategy.name, setting=strategy.setting,
        simulator="bench" if bench else "ideal", reached=e is not None,
        t_k=t_k if t_k is not None else math.nan, x_k=e.x if e else math.nan,
        v_k=e.v if e else math.nan, spec_ok=not failures, spec_failures=failures,
        i_upper_max=float(iu), i_lower_max=float(il),
        strokes=strokes_before(traj.events, t_k if t_k is not None else np.inf),
        energy=energy)
