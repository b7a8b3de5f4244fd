"""How far the ideal analysis carries: digital against ideal.

* :func:`convergence_to_ideal` measures the convergence of the digital loop
  to the ideal one as the sample period shrinks (noise off, ideal sensor,
  plain difference, ideal actuation): error of the turning points and the
  fitted order.
* :func:`diagram_landmarks` reads brute-force landmarks off a Poincaré table
  (ideal or digital alike) and :func:`landmark_shifts` sets two side by side;
  :func:`compare_diagrams` runs the bench sweeps beside an ideal table (Fig. 15).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..bifurcation.sweep import ChainResult, SweepOptions
from ..bifurcation.table import PoincareTable
from ..control import KeyOnLaw
from ..digital.chain import DigitalChain
from ..digital.loop import DigitalOptions, simulate_digital
from ..errors import EmvaInputError
from ..params import Params
from ..simulate import simulate
from .sweep import digital_sweep

__all__ = ["ConvergenceStudy", "DiagramComparison", "compare_diagrams", "convergence_to_ideal",
           "diagram_landmarks", "landmark_shifts"]


@dataclass(frozen=True)
class ConvergenceStudy:
    """Error of the digital loop against the ideal one for each sample period.

    ``x_errors`` (m): largest gap between the first ``n_turns`` turning points;
    ``t_errors`` (s): same for their times; ``rate``: slope of
    ``log x_errors`` against ``log periods`` (1 = first order).
    """

    K: float
    periods: np.ndarray
    x_errors: np.ndarray
    t_errors: np.ndarray
    rate: float
    t_rate: float
    n_turns: int

    def to_dict(self) -> dict:
        return {"K": self.K, "periods": self.periods.tolist(),
                "x_errors": self.x_errors.tolist(), "t_errors": self.t_errors.tolist(),
                "rate": self.rate, "t_rate": self.t_rate, "n_turns": self.n_turns}


def _turns(events, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The first ``n`` points with ``v = 0`` (the sampled loop may pause there)."""
    ev = events.of_kind("turn", "stick")
    return ev.t[:n], ev.x[:n]


def convergence_to_ideal(
    params: Params,
    K: float = 22.0,
    periods: Sequence[float] = (70e-6, 35e-6, 17.5e-6, 8.75e-6),
    *,
    n_turns: int = 8,
    options: DigitalOptions | None = None,
) -> ConvergenceStudy:
    """Turning points of the digital loop (:meth:`DigitalChain.ideal`) against
    the ideal simulator, same gain, same kick-off, from rest at ``x0``."""
    if len(periods) < 2:
        raise EmvaInputError("convergence_to_ideal: give at least two sample periods")
    law = KeyOnLaw.from_params(params, K=float(K), eps=0.0, law="paper")
    half = math.pi * math.sqrt(params["plant.m"] / params["plant.k"])
    kick = law.kickoff.end if law.kickoff is not None else 0.0
    t_end = kick + (n_turns + 2) * half
    ideal = simulate(params, law, t_end=t_end)
    t_ref, x_ref = _turns(ideal.events, n_turns)
    if t_ref.size < n_turns:
        raise EmvaInputError(
            f"convergence_to_ideal: the ideal loop at K = {K:g} N has only {t_ref.size} "
            f"turning points before it stops; use a gain above Fs")
    x_err, t_err = [], []
    for ts in periods:
        traj = simulate_digital(params, law, chain=DigitalChain.ideal(float(ts), params),
                                t_end=t_end + 2 * ts, options=options)
        t_d, x_d = _turns(traj.events, n_turns)
        if t_d.size < n_turns:
            raise EmvaInputError(
                f"convergence_to_ideal: the digital loop at Ts = {ts:g} s stopped after "
                f"{t_d.size} turning points")
        x_err.append(float(np.max(np.abs(x_d - x_ref))))
        t_err.append(float(np.max(np.abs(t_d - t_ref))))
    p = np.asarray(periods, dtype=float)
    xe, te = np.asarray(x_err), np.asarray(t_err)
    rate = float(np.polyfit(np.log(p), np.log(xe), 1)[0])
    t_rate = float(np.polyfit(np.log(p), np.log(te), 1)[0])
    return ConvergenceStudy(float(K), p, xe, te, rate, t_rate, n_turns)


# -- landmarks from brute-force diagrams -------------------------------------------------
def _oscillating(table: PoincareTable, params: Params) -> dict[float, bool]:
    """Per gain: a cycle (turns or impacts with amplitude above 2 Fs / k) or not."""
    x0 = params.x0
    band = 2.0 * params["friction.Fs"] / params["plant.k"]
    out: dict[float, bool] = {}
    for K in np.unique(table.K):
        m = table.K == K
        moving = np.isin(table.kind[m], ("turn", "impact"))
        amp = np.max(np.abs(table.x[m][moving] - x0), initial=0.0)
        out[float(K)] = bool(np.any(moving) and amp > band)
    return out


def _first(gains: list[float], flags: list[bool], method: str) -> dict | None:
    """Least gain (of an ascending list) where ``flags`` turns on for good."""
    for j in range(len(gains) - 1, -1, -1):
        if not flags[j]:
            if j == len(gains) - 1:
                return None
            lo, hi = gains[j], gains[j + 1]
            return {"K": 0.5 * (lo + hi), "interval": [lo, hi], "method": method}
    return {"K": gains[0], "interval": [gains[0], gains[0]], "method": method + " (from the "
            "first gain of the grid)"}


def diagram_landmarks(table: PoincareTable, params: Params) -> dict[str, dict | None]:
    """Brute-force landmarks of one diagram (forward and/or backward rows).

    ``hopf``: the forward branch leaves rest for a cycle; ``fold``: the
    backward branch's cycle dies; ``grazing``: impacts appear on the forward
    branch (backward if there is none); ``target_entry``: the turning points
    reach the target threshold ``xc - rx``. Each is ``{"K", "interval",
    "method"}`` bracketed by neighbouring gains of the grid, or ``None``
    when the grid does not contain it.
    """
    out: dict[str, dict | None] = {"fold": None, "hopf": None, "grazing": None,
                                   "target_entry": None}
    threshold = params["target.x_open"] - params["target.rx"]
    for direction in ("forward", "backward"):
        t = table.select(direction=direction)
        if len(t) == 0:
            continue
        osc = _oscillating(t, params)
        gains = sorted(osc)
        flags = [osc[k] for k in gains]
        if direction == "forward":
            out["hopf"] = _first(gains, flags, "forward sweep: first gain on a cycle")
        else:
            out["fold"] = _first(gains, flags, "backward sweep: last gain on a cycle")
        impacts = [bool(np.any(t.kind[t.K == k] == "impact")) for k in gains]
        reach = [bool(np.any((t.K == k) & (t.x >= threshold) & (t.kind != "rest")))
                 for k in gains]
        if direction == "forward" or out["grazing"] is None:
            out["grazing"] = _first(gains, impacts, f"{direction} sweep: first gain with "
                                    "impacts") or out["grazing"]
        if direction == "forward" or out["target_entry"] is None:
            out["target_entry"] = _first(gains, reach, f"{direction} sweep: first gain whose "
                                         "turning points reach xc - rx") or out["target_entry"]
    return out


def landmark_shifts(ideal: dict[str, dict | None],
                    digital: dict[str, dict | None]) -> list[dict]:
    """Rows ``{name, ideal, digital, shift}`` (N) for the landmarks of both diagrams."""
    rows = []
    for name in ("fold", "hopf", "grazing", "target_entry"):
        a, b = ideal.get(name), digital.get(name)
        ka = a["K"] if a else math.nan
        kb = b["K"] if b else math.nan
        rows.append({"name": name, "ideal": ka, "digital": kb, "shift": kb - ka,
                     "ideal_interval": a["interval"] if a else None,
                     "digital_interval": b["interval"] if b else None})
    return rows


@dataclass(frozen=True)
class DiagramComparison:
    """The bench diagram beside an ideal one at one current limit (Fig. 15)."""

    imax: float
    ideal: dict[str, dict | None]
    digital: dict[str, dict | None]
    shifts: list[dict]
    chains: tuple[ChainResult, ...]

    @property
    def table(self) -> PoincareTable:
        """The bench's Poincaré points (same columns as the ideal table)."""
        return PoincareTable.concat(c.table for c in self.chains)

    def to_dict(self) -> dict:
        return {"imax": self.imax, "landmarks_ideal": self.ideal,
                "landmarks_digital": self.digital, "shifts": self.shifts,
                "points": len(self.table),
                "statuses": {c.direction: c.statuses for c in self.chains}}


def compare_diagrams(params: Params, ideal_table: PoincareTable, directions: Sequence[str],
                     options: SweepOptions, *, imax: float | None = None,
                     chain: DigitalChain | None = None) -> DiagramComparison:
    """Bench sweeps on the grid of ``options`` and their landmark shifts against
    the brute-force landmarks of ``ideal_table`` (both read the same way)."""
    chains = tuple(digital_sweep(params, options.gains(d), d, sweep_options=options,
                                 imax=imax, chain=chain) for d in directions)
    imax_value = chains[0].imax if chains else params["magnet.Imax"]
    at = params if imax is None else params.replace({"magnet.Imax": float(imax)})
    ideal = diagram_landmarks(ideal_table.select(imax=imax_value) if len(ideal_table)
                              else ideal_table, at)
    digital = diagram_landmarks(PoincareTable.concat(c.table for c in chains), at)
    return DiagramComparison(imax_value, ideal, digital, landmark_shifts(ideal, digital), chains)
