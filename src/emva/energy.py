"""Electrical energy of a manoeuvre: what the supply gives, and where it goes.

On the virtual bench the supply energy is integrated inside the simulator
with the coil states: ``p = V (m_u i_u + m_l i_l)`` with each coil's
switching mode ``m`` (+1 on the supply, 0 freewheeling, -1 reverse: energy
back to the supply), and the copper loss ``R (i_u^2 + i_l^2)`` alongside
(rule 10 of :mod:`emva.digital._kernel`). It goes to copper loss, stored
magnetic energy and mechanical work.

The ideal loop has no coils: :func:`ideal_energy_estimate` gives the copper
loss of the currents the force-to-current inversion asks for, named as an
estimate (no stored energy, no switching).

:func:`phase_energy` splits one run at the start of the catch and at the
armature held, plus a holding window: ``keyon_J + landing_J + hold_J`` is
the whole run's supply energy.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .magnet import ForceLaw, coil_currents

__all__ = ["EnergyAccount", "fixed_gap_coil_energy", "ideal_energy_estimate", "phase_energy"]


@dataclass(frozen=True)
class EnergyAccount:
    """Energy of one manoeuvre (J, W, A).

    ``keyon_J``: supply energy from the start to the start of the catch;
    ``landing_J``: from there to the armature held; ``hold_W``: mean supply
    power while holding (over ``hold_window`` s); ``total_J``: the whole run,
    holding window included; ``copper_J``: copper loss of the whole run;
    ``peak_current_A``, ``peak_power_W``: largest coil current and supply
    power. ``basis``: ``"bench"`` (integrated from the coil states) or
    ``"estimate"`` (copper loss of the inverted currents, ideal loop).
    """

    keyon_J: float
    landing_J: float
    hold_W: float
    copper_J: float
    peak_current_A: float
    peak_power_W: float
    total_J: float
    hold_window: float
    basis: str

    @property
    def hold_J(self) -> float:
        return self.hold_W * self.hold_window

    def to_dict(self) -> dict:
        return asdict(self)


def phase_energy(e_start: float, e_catch: float, e_held: float, e_end: float, *,
                 copper_J: float, peak_current_A: float, peak_power_W: float,
                 hold_window: float, basis: str) -> EnergyAccount:
    """Split a run's cumulative supply energy at the catch and at the hold.

    ``e_*`` are the cumulative supply energy (J) at the run's start, the
    start of the catch, the armature held, and the end of the holding
    window. A phase that never started (NaN) takes the rest of the run.
    """
    if math.isnan(e_catch):
        e_catch = e_end
    if math.isnan(e_held):
        e_held = e_end
    hold_W = (e_end - e_held) / hold_window if hold_window > 0 else math.nan
    return EnergyAccount(e_catch - e_start, e_held - e_catch, hold_W, copper_J, peak_current_A,
                         peak_power_W, e_end - e_start, hold_window, basis)


def ideal_energy_estimate(law: ForceLaw, t: np.ndarray, x: np.ndarray, u: np.ndarray, *,
                          xM: float, imax: float, R: float, t_catch: float, t_held: float,
                          i_hold: float, hold_window: float) -> EnergyAccount:
    """Copper-loss estimate of an ideal-loop run from its samples ``t, x, u``.

    The currents are those of the force-to-current inversion (one coil at a
    time); the energy is ``int R i^2 dt`` by the trapezoidal rule, split at
    ``t_catch`` and ``t_held``; the holding window adds ``R i_hold^2``.
    """
    split = coil_currents(law, u, x, xM, imax)
    p = R * (split.i_upper ** 2 + split.i_lower ** 2)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))])

    def at(ti: float) -> float:
        return float(np.interp(ti, t, cum)) if math.isfinite(ti) else math.nan

    e_run = float(cum[-1]) if cum.size else 0.0
    hold_W = R * i_hold ** 2
    e_held = at(t_held)
    if not math.isfinite(e_held):  # never held: no holding window
        hold_window = 0.0
    e_end = (e_held if math.isfinite(e_held) else e_run) + hold_W * hold_window
    i_all = np.concatenate([split.i_upper, split.i_lower, [i_hold]])
    return phase_energy(0.0, at(t_catch), e_held, e_end, copper_J=e_end,
                        peak_current_A=float(i_all.max()),
                        peak_power_W=float(max(p.max(initial=0.0), hold_W)),
                        hold_window=hold_window, basis="estimate")


def fixed_gap_coil_energy(V: float, R: float, L: float, t: float) -> dict:
    """Closed form of a coil of inductance ``L`` at a fixed gap switched onto ``V`` at 0.

    ``i = V/R (1 - exp(-t/tau))``, ``tau = L/R``; supply ``int V i dt``; copper
    loss = supply - stored ``L i^2 / 2``.
    """
    tau = L / R
    i = V / R * -math.expm1(-t / tau)
    supply = V * V / R * (t + tau * math.expm1(-t / tau))
    stored = 0.5 * L * i * i
    return {"current": i, "supply": supply, "stored": stored, "copper": supply - stored}
