"""The first-lift manoeuvre (Fig. 19) through the digital chain.

:func:`digital_keyon` returns the fields of the ideal key-on result
(those of :class:`emva.keyon.KeyOnResult`, same names and meaning) so one
table can hold both, plus what only the bench
has: the sample at which the controller detected the target, the dead zone
used and the estimator's phase delay at the natural frequency.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal

from ..control import Catch, KeyOnLaw
from ..digital.chain import DigitalChain
from ..digital.loop import DigitalLoop, DigitalOptions
from ..digital.sensor import EstimatorDelay
from ..energy import phase_energy
from ..errors import ParameterError
from ..keyon import KeyOnResult, _landing_kind, natural_rise_time
from ..landing import LandingLaw, landing_limits, reach_binding, summarize_landing
from ..params import Params
from ..target import TargetRegion

__all__ = ["DigitalKeyOnResult", "digital_keyon", "digital_keyon_many"]


@dataclass(frozen=True)
class DigitalKeyOnResult(KeyOnResult):
    """One digital key-on manoeuvre (SI units): the fields of
    :class:`emva.keyon.KeyOnResult`, then the digital ones.

    ``t_k, x_k, v_k``: first entry of the true state into the target region;
    ``i_*_max``: the largest actual coil currents before the catch;
    ``spec_ok``: eq. (8), ``t_n <= t_k <= t_max`` with both currents in
    ``[0, Imax]``; ``caught``: the catching coil then held the armature on the
    stop; ``t_seat``: when it came to rest there; ``v_seat``: its first
    landing speed. ``t_detect, x_detect, v_detect``: the sample where the
    controller's estimate was inside the target (the catch starts there).
    """

    t_detect: float = math.nan
    x_detect: float = math.nan
    v_detect: float = math.nan
    eps: float = math.nan
    estimator_delay: EstimatorDelay | None = None
    sample_period: float = math.nan

    def to_dict(self) -> dict:
        out = super().to_dict()
        d = self.estimator_delay
        out["digital"] = {
            "t_detect": self.t_detect, "x_detect": self.x_detect, "v_detect": self.v_detect,
            "eps": self.eps, "sample_period": self.sample_period,
            "estimator_delay": None if d is None else {
                "frequency": d.frequency, "phase_deg": d.phase_deg, "delay": d.delay,
                "gain": d.gain},
        }
        return out


def digital_keyon(
    params: Params,
    K: float | None = None,
    *,
    target: Literal["open", "closed"] | None = None,
    law: Literal["paper", "energy"] | None = None,
    catch: bool = True,
    chain: DigitalChain | None = None,
    t_end: float | None = None,
    samples: int = 20001,
    options: DigitalOptions | None = None,
    keep_trajectory: bool = True,
    landing: str | None = None,
) -> DigitalKeyOnResult:
    """:func:`emva.keyon.keyon` through the digital chain (Fig. 19 on the bench).

    The valve starts at rest at ``x0`` and the ``[control]`` kick-off
    releases it; ``K`` defaults to ``control.K``, ``target`` to
    ``target.stop``, ``law`` to ``control.law``, ``chain`` to the set's
    ``[sensor]`` and ``[coil]``; ``t_end`` to ``2 t_max + 50 ms`` (the run
    ends earlier once the valve is held). ``landing``: ``"feedforward"`` or
    ``"soft"`` (:mod:`emva.landing`); once held the loop goes on for
    ``landing.hold_window`` to measure the holding power, and the result
    carries the landing summary and the supply energy integrated from the
    coil states. ``None`` (the default): the feed-forward catch without
    those.
    """
    kind = _landing_kind(landing)
    target = target or params["target.stop"]
    law = law or params["control.law"]
    if target not in ("open", "closed"):
        raise ParameterError(f"target.stop = {target!r}: expected 'open' or 'closed'")
    if law not in ("paper", "energy"):
        raise ParameterError(f"control.law = {law!r}: expected 'paper' or 'energy'")
    control = KeyOnLaw.from_params(params)
    control = replace(control, K=control.K if K is None else float(K), law=law)
    chain = chain or DigitalChain.from_params(params)
    t_max = params["target.t_max"]
    t_end = 2.0 * t_max + 0.05 if t_end is None else t_end
    region = TargetRegion.from_params(params, target)
    catch_obj = Catch(params["control.catch_current"], target) if catch else None
    landing_law = LandingLaw.from_params(params) if kind == "soft" else None
    loop = DigitalLoop(params, control, chain=chain, target=region, stop_at_target=not catch,
                       catch=catch_obj, options=options,
                       landing=landing_law)
    traj = loop.run(t_end, samples)
    summary = energy = None
    if catch and traj.entry is not None and kind is not None:
        summary, energy = _bench_landing(params, loop, traj, kind, target,
                                         landing_law or LandingLaw.from_params(params))
    t_n = natural_rise_time(params)
    imax = params["magnet.Imax"]
    nan = math.nan
    e, det, seat = traj.entry, traj.detection, traj.seat
    iu, il = traj.keyon_current_max
    reached = e is not None
    saturated = max(iu, il) > imax * (1 + 1e-9)
    failures = []
    if not reached:
        failures.append("target not reached")
    else:
        if e.t < t_n:
            failures.append(f"t_k = {e.t:.4g} s below the natural rise time {t_n:.4g} s")
        if e.t > t_max:
            failures.append(f"t_k = {e.t:.4g} s above t_max = {t_max:.4g} s")
    if saturated:
        failures.append(f"coil current above Imax = {imax:g} A")
    return DigitalKeyOnResult(
        K=control.K, imax=imax, law=law, target=target, reached=reached,
        t_k=e.t if e else nan, x_k=e.x if e else nan, v_k=e.v if e else nan,
        t_n=t_n, t_max=t_max, spec_ok=not failures, spec_failures=tuple(failures),
        i_upper_max=iu, i_lower_max=il, current_saturated=saturated,
        caught=traj.t_held is not None,
        t_seat=traj.t_held if traj.t_held is not None else nan,
        v_seat=abs(seat.v) if seat else nan,
        t_detect=det.t if det else nan, x_detect=det.x if det else nan,
        v_detect=det.v if det else nan, eps=traj.eps,
        estimator_delay=chain.estimator_delay(params), sample_period=chain.sample_period,
        trajectory=traj if keep_trajectory else None, landing=summary, energy=energy,
    )


def _bench_landing(params: Params, loop: DigitalLoop, traj, kind: str, stop: str,
                   law: LandingLaw):
    """Landing summary and supply energy of a bench catch; holds on for the window."""
    i_limit = loop.chain.iref_max(params["magnet.Imax"])
    ff_current = min(params["control.catch_current"], i_limit)
    limits = landing_limits(params, loop.plant.law, law, stop, i_limit,
                            None if kind == "soft" else ff_current)
    marks = dict(traj.energy_marks)
    window = params["landing.hold_window"]
    t_start = traj.detection.t if traj.detection is not None else traj.entry.t
    why = None
    if traj.t_held is not None:
        hold = loop.run(loop.t + window)
        marks["e_end"], marks["copper_end"] = (hold.energy_marks["e_end"],
                                               hold.energy_marks["copper_end"])
        for key in ("i_peak", "p_peak"):
            marks[key] = max(marks[key], hold.energy_marks[key])
    else:
        window = 0.0
        x, v = ((traj.detection.x, traj.detection.v) if traj.detection is not None
                else (traj.entry.x, traj.entry.v))
        if kind == "feedforward":
            why = reach_binding(law.pack(params, stop, loop.force.data, i_limit),
                                loop.force.data, x, v, i_limit)
        else:  # the soft law retries on later approaches: name the run's end
            why = f"the armature was not held on the stop by t = {loop.t:.4g} s"
    x_stop = params["plant.x_max"] if stop == "open" else params["plant.x_min"]
    summary = summarize_landing(kind, traj.events, t_start, traj.t_held, x_stop, limits.i_hold,
                                limits, params["landing.v_target"], why)
    energy = phase_energy(marks["e_start"], marks["e_catch"], marks["e_held"], marks["e_end"],
                          copper_J=marks["copper_end"] - marks["copper_start"],
                          peak_current_A=marks["i_peak"], peak_power_W=marks["p_peak"],
                          hold_window=window, basis="bench")
    return summary, energy


def digital_keyon_many(params: Params, gains: Sequence[float], **kw) -> list[DigitalKeyOnResult]:
    """:func:`digital_keyon` for each gain (one compiled loop runs in a few ms)."""
    return [digital_keyon(params, float(k), **kw) for k in gains]
