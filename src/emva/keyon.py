"""The key-on manoeuvre: first lift from rest to a target region, then catch.

:func:`keyon` runs the closed loop of eqs. (16)-(20) from rest at ``x0``
(released by the kick-off), locates the key-on time ``t_k`` (first entry
into ``Omega``) as an event, checks the specification (8) and, unless
asked not to, simulates the catch until the armature is held on the stop.
:func:`keyon_many` does the same for several gains, as tasks of a runner.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .control import Catch, KeyOnLaw
from .energy import EnergyAccount, ideal_energy_estimate
from .errors import ParameterError
from .landing import LandingLaw, LandingSummary, landing_limits, reach_binding, summarize_landing
from .magnet import coil_currents
from .params import Params
from .runner import Runner, serial
from .simulate import Plant, SimulationOptions, Trajectory, simulate
from .target import TargetRegion

__all__ = ["KeyOnResult", "keyon", "keyon_many", "natural_rise_time"]

#: Reported by the paper for its prototype at K = 22 N (Section VI-B).
PAPER_EXPERIMENT = {"K": 22.0, "x_k": 6.17e-3, "v_k": 0.07, "t_open": 70.2e-3}


def natural_rise_time(params: Params) -> float:
    """Time of the free, undamped valve from rest at one stop to the other.

    The armature released at the opposite stop swings through ``x0``; with
    symmetric stops this is half a period, ``pi sqrt(m / k)``.
    """
    w = math.sqrt(params["plant.k"] / params["plant.m"])
    x0 = params.x0
    a = max(x0 - params["plant.x_min"], params["plant.x_max"] - x0)
    b = min(x0 - params["plant.x_min"], params["plant.x_max"] - x0)
    # from rest at amplitude a the far stop at distance b is reached at
    # w t = pi - arccos(b / a)
    return (math.pi - math.acos(b / a)) / w


@dataclass(frozen=True)
class KeyOnResult:
    """Outcome of one key-on manoeuvre (SI units).

    ``reached``: the trajectory entered ``Omega`` before ``t_end``; ``t_k``,
    ``x_k``, ``v_k``: the entry time and state; ``spec_ok``: eq. (8) holds
    (``t_n <= t_k <= t_max`` and both currents within ``[0, Imax]`` during the
    key-on phase); ``caught``: the catching coil then held the armature on
    the stop; ``t_seat``: when it came to rest there (the whole first
    opening); ``v_seat``: its first landing speed on the stop.
    """

    K: float
    imax: float
    law: str
    target: str
    reached: bool
    t_k: float
    x_k: float
    v_k: float
    t_n: float
    t_max: float
    spec_ok: bool
    spec_failures: tuple[str, ...]
    i_upper_max: float
    i_lower_max: float
    current_saturated: bool
    caught: bool
    t_seat: float
    v_seat: float
    trajectory: Trajectory | None = field(default=None, repr=False, compare=False)
    landing: LandingSummary | None = None  # the catch (emva.landing)
    energy: EnergyAccount | None = None  # the supply energy (emva.energy)

    def to_dict(self) -> dict:
        keys = ("K", "imax", "law", "target", "reached", "t_k", "x_k", "v_k", "spec_ok",
                "i_upper_max", "i_lower_max", "current_saturated", "caught", "t_seat",
                "v_seat", "t_n", "t_max")
        out = {k: getattr(self, k) for k in keys}
        out["spec_failures"] = list(self.spec_failures)
        if self.landing is not None:
            out["landing"] = self.landing.to_dict()
        if self.energy is not None:
            out["energy"] = self.energy.to_dict()
        return out

    def plot(self, path=None):
        from .plotting.keyon import plot_keyon

        return plot_keyon(self, path)


def _check_inputs(params: Params, K: float, target: str, law: str) -> None:
    if not math.isfinite(K) or K < 0:
        raise ParameterError(f"control.K = {K:g}: expected a finite gain >= 0 N")
    if target not in ("open", "closed"):
        raise ParameterError(f"target.stop = {target!r}: expected 'open' or 'closed'")
    if law not in ("paper", "energy"):
        raise ParameterError(f"control.law = {law!r}: expected 'paper' or 'energy'")


def keyon(
    params: Params,
    K: float | None = None,
    *,
    target: str | None = None,
    law: str | None = None,
    catch: bool = True,
    t_end: float | None = None,
    samples: int = 20001,
    control: KeyOnLaw | None = None,
    options: SimulationOptions | None = None,
    keep_trajectory: bool = True,
    plant: Plant | None = None,
    landing: str | None = None,
) -> KeyOnResult:
    """Run the key-on manoeuvre with gain ``K`` (default ``control.K``).

    The valve starts at rest at ``x0``; the kick-off of ``[control]``
    releases it (a kick-off towards the target's stop, unless the file says
    otherwise). ``t_end`` defaults to ``t_max`` plus time for the catch.
    ``landing``: ``"feedforward"``, the paper's fixed catching current, or
    ``"soft"``, the soft-landing law of :mod:`emva.landing` (settings in
    ``[landing]``); the result then carries the landing summary and the
    energy estimate (copper loss of the inverted currents). ``None`` (the
    default): the feed-forward catch without those.
    """
    kind = _landing_kind(landing)
    target = target or params["target.stop"]
    law = law or params["control.law"]
    control = control or KeyOnLaw.from_params(params)
    K = control.K if K is None else float(K)
    _check_inputs(params, K, target, law)
    control = replace(control, K=K, law=law)
    region = TargetRegion.from_params(params, target)
    t_max = params["target.t_max"]
    t_end = 2.0 * t_max + 0.05 if t_end is None else t_end
    catch_obj = replace(Catch.from_params(params), stop=target) if catch else None
    plant = plant or Plant.from_params(params)
    soft = LandingLaw.from_params(params) if kind == "soft" else None
    traj = simulate(params, control, x_init=params.x0, v_init=0.0, t_end=t_end,
                    t_eval=samples, target=region, stop_at_target=not catch, catch=catch_obj,
                    options=options, plant=plant, landing=soft)
    t_n = natural_rise_time(params)
    imax = params["magnet.Imax"]
    entry = traj.entry
    reached = entry is not None
    t_k = entry.t if reached else math.nan

    # coil currents of the key-on phase by force-to-current inversion
    phase = traj.t <= t_k if reached else np.ones(traj.t.size, dtype=bool)
    split = coil_currents(plant.law, traj.u[phase], traj.x[phase],
                          params["plant.xM"], imax)
    i_up = float(split.i_upper.max(initial=0.0))
    i_lo = float(split.i_lower.max(initial=0.0))

    failures = []
    if not reached:
        failures.append("target not reached")
    else:
        if t_k < t_n:
            failures.append(f"t_k = {t_k:.4g} s below the natural rise time {t_n:.4g} s")
        if t_k > t_max:
            failures.append(f"t_k = {t_k:.4g} s above t_max = {t_max:.4g} s")
    if split.any_saturated:
        failures.append(f"coil current above Imax = {imax:g} A")

    caught = False
    t_seat = v_seat = math.nan
    if catch and reached:
        caught = traj.status == "held"
        if caught:
            t_seat = traj.final["t"]
        stop_x = params["plant.x_max"] if target == "open" else params["plant.x_min"]
        ev = traj.events.of_kind("impact", "rest_on_stop")
        after = (ev.t >= t_k) & np.isclose(ev.x, stop_x, rtol=0, atol=1e-12)
        if np.any(after):
            j = int(np.argmax(after))
            v_seat = float(abs(ev.v[j]))
    summary = energy = None
    if catch and reached and kind is not None:
        summary, energy = _ideal_landing(params, plant, traj, kind, target, t_k,
                                         t_seat if caught else None, catch_obj)
    return KeyOnResult(
        K=K, imax=imax, law=law, target=target, reached=reached, t_k=t_k,
        x_k=entry.x if reached else math.nan, v_k=entry.v if reached else math.nan,
        t_n=t_n, t_max=t_max, spec_ok=not failures, spec_failures=tuple(failures),
        i_upper_max=i_up, i_lower_max=i_lo, current_saturated=split.any_saturated,
        caught=caught, t_seat=t_seat, v_seat=v_seat,
        trajectory=traj if keep_trajectory else None, landing=summary, energy=energy,
    )


def _landing_kind(landing: str | None) -> str | None:
    if landing not in (None, "feedforward", "soft"):
        raise ParameterError(f"landing = {landing!r}: expected 'feedforward' or 'soft'")
    return landing


def _ideal_landing(params: Params, plant: Plant, traj: Trajectory, kind: str, stop: str,
                   t_k: float, t_held: float | None, catch: Catch):
    """Landing summary and energy estimate of an ideal-loop catch."""
    from .digital.actuator import ForceTable

    law = LandingLaw.from_params(params)
    imax = params["magnet.Imax"]
    limits = landing_limits(params, plant.law, law, stop, imax,
                            None if kind == "soft" else catch.current)
    x_stop = params["plant.x_max"] if stop == "open" else params["plant.x_min"]
    why = None
    if t_held is None:
        table = ForceTable.from_law(plant.law).data
        why = reach_binding(law.pack(params, stop, table, imax), table, traj.entry.x,
                            traj.entry.v, imax)
    summary = summarize_landing(kind, traj.events, t_k, t_held, x_stop, limits.i_hold, limits,
                                params["landing.v_target"], why)
    energy = ideal_energy_estimate(
        plant.law, traj.t, traj.x, traj.u, xM=params["plant.xM"], imax=imax,
        R=params["coil.R"], t_catch=t_k, t_held=t_held if t_held is not None else math.nan,
        i_hold=limits.i_hold, hold_window=params["landing.hold_window"])
    return summary, energy


def _keyon_job(args: tuple) -> KeyOnResult:
    params, K, kw = args
    return keyon(params, K, **kw)


def keyon_many(params: Params, gains: Sequence[float], *, runner: Runner | None = None,
               **kw) -> list[KeyOnResult]:
    """:func:`keyon` for each gain, the gains as tasks of ``runner`` (default:
    here, one after the other)."""
    gains = [float(k) for k in gains]
    for k in gains:
        _check_inputs(params, k, kw.get("target") or params["target.stop"],
                      kw.get("law") or params["control.law"])
    jobs = [(params, k, kw) for k in gains]
    return serial(runner).map(_keyon_job, jobs, stage="key-on")
