"""Experimental-style bifurcation diagram through the digital chain (Fig. 15).

Same output as the ideal brute-force sweep (:mod:`emva.bifurcation.sweep`):
a :class:`~emva.bifurcation.table.PoincareTable` of turning points, impacts
and rest states after a transient, one chain per direction, so the two
diagrams overlay.

The bench procedures differ from the ideal ones where the sampled law
forces them to:

* **forward** (``K`` rising, green markers of Fig. 15): every gain starts
  from the release state, at rest at ``x0``, with the ``[control]``
  kick-off, as a key-on does on the bench. Continuation from rest cannot
  work here: at rest the estimate is inside the dead zone, the law requests
  nothing, so rest is an equilibrium for every ``K`` (the ideal sweep
  perturbs the unstable equilibrium instead);
* **backward** (``K`` falling, red markers): from near the closed position
  ``(1 mm, 0)`` with the whole state (currents, sensor, estimator)
  carried from one gain to the next, no kick-off.

The noise of each gain's run is its own stream of the sensor seed, so a
sweep is reproducible. Rows have the kinds of the ideal table; a stick
followed later by a slip (noise and coil lag make the sampled loop hunt at
low gains) is a ``rest`` row at the position where the armature paused.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..bifurcation.sweep import ChainResult, SweepOptions
from ..bifurcation.table import PoincareTable
from ..control import KeyOnLaw
from ..digital.chain import DigitalChain
from ..digital.loop import DigitalLoop, DigitalOptions, DigitalTrajectory
from ..errors import EmvaInputError
from ..params import Params
from ..simulate import Plant

__all__ = ["digital_sweep"]

_SWEEP_OPTIONS = DigitalOptions(max_events=50_000)


def _section_rows(traj: DigitalTrajectory, imax: float, direction: str, K: float,
                  t0: float, transient: float, samples: int) -> list[tuple]:
    """Rows of one run; ``t`` counts from the run's start, as in the ideal table."""
    if traj.status in ("rest", "held"):
        f = traj.final
        return [(imax, direction, K, "rest", f["x"], 0.0, f["t"] - t0)]
    ev = traj.events.of_kind("turn", "impact", "stick")
    keep = ev.t >= t0 + transient
    t = ev.t[keep][-samples:] - t0
    x, v = ev.x[keep][-samples:], ev.v[keep][-samples:]
    kinds = np.asarray(ev.kind, dtype=object)[keep][-samples:]
    kinds[kinds == "stick"] = "rest"  # a pause at v = 0 before the next slip
    return [(imax, direction, K, str(k), float(xx), float(vv), float(tt))
            for k, xx, vv, tt in zip(kinds, x, v, t, strict=True)]


def digital_sweep(
    params: Params,
    Ks: Sequence[float],
    direction: str,
    *,
    transient: float = 0.3,
    samples: int = 40,
    imax: float | None = None,
    chain: DigitalChain | None = None,
    backward_start: tuple[float, float] = (1e-3, 0.0),
    options: DigitalOptions | None = None,
    sweep_options: SweepOptions | None = None,
) -> ChainResult:
    """Poincaré points of the digital loop for each gain of ``Ks``, in order.

    ``direction`` is ``"forward"`` or ``"backward"`` (procedures in the
    module docstring); ``sweep_options``, when given, supplies
    ``transient``, ``samples`` and ``backward_start`` of an ideal sweep so
    both use the same settings. Each run lasts ``transient`` plus a window
    of ``samples / 2 + 2`` natural periods.
    """
    if direction not in ("forward", "backward"):
        raise EmvaInputError(f"direction = {direction!r}: expected forward or backward")
    if sweep_options is not None:
        transient, samples = sweep_options.transient, sweep_options.samples
        backward_start = sweep_options.backward_start
    if not (math.isfinite(transient) and transient >= 0) or samples < 1:
        raise EmvaInputError("digital sweep: expected transient >= 0 s and samples >= 1")
    if imax is not None and float(imax) != params["magnet.Imax"]:
        params = params.replace({"magnet.Imax": float(imax), "control.catch_current":
                                 min(params["control.catch_current"], float(imax))})
    imax_value = params["magnet.Imax"]
    chain = chain or DigitalChain.from_params(params)
    options = options or _SWEEP_OPTIONS
    plant = Plant.from_params(params)
    period = 2.0 * math.pi * math.sqrt(params["plant.m"] / params["plant.k"])
    span = transient + (0.5 * samples + 2.0) * period
    base = KeyOnLaw.from_params(params)
    rows: list[tuple] = []
    statuses: dict[str, int] = {}
    started = time.perf_counter()
    loop: DigitalLoop | None = None
    for j, K in enumerate(float(k) for k in Ks):
        if direction == "forward":
            law = replace(base, K=K, law="paper")
            loop = DigitalLoop(params, law, chain=chain, options=options, plant=plant,
                               stream=j + 1)
        elif loop is None:
            law = replace(base, K=K, law="paper", kickoff=None)
            loop = DigitalLoop(params, law, chain=chain, x_init=backward_start[0],
                               v_init=backward_start[1], options=options, plant=plant,
                               stream=j + 1)
        else:
            loop.set_gain(K)
        t0 = loop.t
        traj = loop.run(t0 + span)
        statuses[traj.status] = statuses.get(traj.status, 0) + 1
        rows.extend(_section_rows(traj, imax_value, direction, K, t0, transient, samples))
    return ChainResult(imax_value, direction, PoincareTable.from_rows(rows), statuses,
                       len(Ks), (), time.perf_counter() - started)
