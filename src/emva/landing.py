"""The second phase of the first lift: catching the armature on the stop.

After the key-on law brings the armature into ``Omega`` the paper catches it
with a fixed (feed-forward) current on the catching coil. :class:`LandingLaw`
describes the alternative, a soft-landing controller (the compiled law and
its contract: :mod:`emva._landing_law`): track a reference speed that falls
linearly to ``v_contact`` at the stop, by cancelling the spring and the
friction through the force-to-current inversion, then hold with the least
current that keeps the armature on the stop with a stated margin.

:class:`LandingSummary` is what a landing achieved (contact speed,
rebounds, landing time, holding current) and, when it is not soft, which
limit binds; :func:`landing_limits` checks the limits before any simulation.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from .errors import ParameterError
from .magnet import ForceLaw
from .params import Params

__all__ = ["LandingLaw", "LandingLimits", "LandingSummary", "LandingTrace", "landing_limits",
           "landing_trace", "reach_binding", "summarize_landing"]

Kind = Literal["feedforward", "soft"]


@dataclass(frozen=True)
class LandingLaw:
    """Soft-landing controller settings (SI units); see ``[landing]`` in docs/parameters.md.

    ``v_contact`` (m/s) and ``slope`` (1/s) define the reference speed
    ``w_ref(d) = v_contact + slope d`` at distance ``d`` from the stop;
    ``gain`` (1/s) is the tracking rate; ``hold_margin`` the holding force
    above the spring force at the stop. The bench settings: ``v_plan``
    (m/s), the contact speed its planned approach aims at,
    ``contact_distance`` (m, 0 = automatic) and ``delay_compensation``.
    """

    v_contact: float = 0.012
    slope: float = 300.0
    gain: float = 500.0
    hold_margin: float = 0.2
    v_plan: float = 0.05
    contact_distance: float = 0.0
    delay_compensation: bool = True

    def __post_init__(self) -> None:
        for name in ("v_contact", "slope", "gain", "v_plan"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"landing.{name} = {value:g}: expected a finite number > 0")
        for name in ("hold_margin", "contact_distance"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"landing.{name} = {value:g}: expected a finite number >= 0")

    @classmethod
    def from_params(cls, params: Params) -> LandingLaw:
        s = params.landing
        return cls(s["v_contact"], s["slope"], s["gain"], s["hold_margin"], s["v_plan"],
                   s["contact_distance"], bool(s["delay_compensation"]))

    def time_along_reference(self, d: float) -> float:
        """Time the reference takes from distance ``d`` (m) to the stop."""
        return math.log1p(self.slope * d / self.v_contact) / self.slope

    def pack(self, params: Params, stop: str, force_table: np.ndarray, i_limit: float, *,
             delay: float = 0.0, lead: float = 0.0, sample_period: float = 0.0,
             instant_current: bool = False,
             contact_distance: float | None = None) -> np.ndarray:
        """The compiled law's parameter array (layout of :mod:`emva._landing_law`).

        ``force_table``: ``F(i, g)`` as the kernels read it; ``i_limit``: the
        largest current the catching coil is driven to; ``delay``: the
        velocity estimate's lag to compensate (s); ``lead``: the reading's (s);
        ``sample_period``: the controller's (s); ``instant_current``: the
        currents follow their references at once (an ideal actuator).
        """
        from . import _landing_law as LL  # compiled on first use, not on import
        from ._force import current_for

        L = np.zeros(LL.L_SIZE)
        sigma = 1.0 if stop == "open" else -1.0
        x_stop = params["plant.x_max"] if stop == "open" else params["plant.x_min"]
        L[LL.L_M], L[LL.L_K], L[LL.L_X0] = params["plant.m"], params["plant.k"], params.x0
        L[LL.L_XSTOP], L[LL.L_DIR] = x_stop, sigma
        L[LL.L_GSTOP] = params["plant.xM"] - x_stop if stop == "open" else x_stop
        L[LL.L_VC], L[LL.L_LAM], L[LL.L_KAPPA] = self.v_contact, self.slope, self.gain
        L[LL.L_FHOLD] = self.hold_force(params, stop)
        if force_table.size > 1:  # the currents of the bench law (the ideal loop has none)
            L[LL.L_IHOLD] = current_for(force_table, L[LL.L_FHOLD], L[LL.L_GSTOP])
            spring = params["plant.k"] * abs(x_stop - params.x0)
            L[LL.L_IBAL] = current_for(force_table, spring, L[LL.L_GSTOP])
        L[LL.L_VPLAN] = self.v_plan
        L[LL.L_TS] = sample_period
        L[LL.L_INSTANT] = 1.0 if instant_current else 0.0
        L[LL.L_TAU] = delay if self.delay_compensation else 0.0
        L[LL.L_LEAD] = lead if self.delay_compensation else 0.0
        L[LL.L_DCONTACT] = (self.contact_distance if contact_distance is None
                            else contact_distance)
        f = params.friction
        L[LL.L_FC], L[LL.L_FS], L[LL.L_VS] = f["Fc"], f["Fs"], f["vs"]
        L[LL.L_DELTA], L[LL.L_B] = f["delta"], f["b"]
        c = params.coil
        L[LL.L_R], L[LL.L_V] = c["R"], c["V"]
        L[LL.L_LS], L[LL.L_LC], L[LL.L_LG] = c["L_leak"], c["L_c"], c["L_g0"]
        L[LL.L_IMAX] = i_limit
        # planning flights: 10 us steps (a few per sample) over at most 20 ms
        L[LL.L_DT_PRED], L[LL.L_T_PRED] = 10e-6, 20e-3
        return L

    def hold_force(self, params: Params, stop: str) -> float:
        """Force the catching magnet holds with on the stop (rule 4 of the law)."""
        x_stop = params["plant.x_max"] if stop == "open" else params["plant.x_min"]
        return (1.0 + self.hold_margin) * params["plant.k"] * abs(x_stop - params.x0)


@dataclass(frozen=True)
class LandingLimits:
    """What the coils can do at the stop, before any simulation (SI units).

    ``i_hold_min``: the current whose force equals the spring at the stop;
    ``i_hold``: with the margin; ``i_limit``: the largest current the
    catching coil gets (``Imax``, or ``Imax - outer_band`` on the bench).
    ``hold_ok``: ``i_hold <= i_limit``.
    """

    i_hold_min: float
    i_hold: float
    i_limit: float
    margin: float

    @property
    def hold_ok(self) -> bool:
        return self.i_hold <= self.i_limit

    def binding(self) -> str | None:
        if self.i_hold < self.i_hold_min:
            return (f"holding current: {self.i_hold:.2f} A below the {self.i_hold_min:.2f} A "
                    f"the springs need at the stop")
        if self.hold_ok:
            return None
        return (f"holding current: {self.i_hold:.2f} A ({self.i_hold_min:.2f} A against the "
                f"springs, {self.margin:+.0%} force margin) above the {self.i_limit:.2f} A the "
                f"catching coil can carry")


def landing_limits(params: Params, law: ForceLaw, landing: LandingLaw, stop: str,
                   i_limit: float, i_hold: float | None = None) -> LandingLimits:
    """The holding currents of ``landing`` at ``stop`` against ``i_limit``.

    ``i_hold`` replaces the law's holding current (a feed-forward catch holds
    with its fixed current).
    """
    x_stop = params["plant.x_max"] if stop == "open" else params["plant.x_min"]
    g = params["plant.xM"] - x_stop if stop == "open" else x_stop
    spring = params["plant.k"] * abs(x_stop - params.x0)
    i_min = float(law.current(spring, g))
    if i_hold is None:
        i_hold = float(law.current(landing.hold_force(params, stop), g))
        margin = landing.hold_margin
    else:
        margin = float(law.force(i_hold, g)) / spring - 1.0
    return LandingLimits(i_min, float(i_hold), float(i_limit), margin)


@dataclass(frozen=True)
class LandingSummary:
    """Outcome of the catch (SI units).

    ``v_contact``: speed at the first contact with the stop after the catch
    started; ``rebounds`` and ``max_rebound``: flights off the stop after it
    and the largest distance reached; ``t_landing``: from the start of the
    catch to the armature held; ``i_hold``: the holding current;
    ``feasible``: held with a current within the limit; ``soft``: also
    ``v_contact <= v_target``; ``binding``: the limit that prevents a soft
    landing (``None`` when it is soft).
    """

    kind: str
    v_contact: float
    rebounds: int
    max_rebound: float
    t_landing: float
    i_hold: float
    feasible: bool
    soft: bool
    binding: str | None
    v_target: float

    def to_dict(self) -> dict:
        return asdict(self)


def summarize_landing(kind: str, events, t_start: float, t_held: float | None,
                      x_stop: float, i_hold: float, limits: LandingLimits, v_target: float,
                      reach_binding: str | None = None) -> LandingSummary:
    """Contact speed, rebounds and timing from an event log (``t, kind, x, v``).

    ``t_start``: when the catch started; ``t_held``: when the armature came
    to rest on the stop (``None``: never); ``reach_binding``: the reason the
    stop could not be reached, when the caller knows it.
    """
    t, kinds, x, v = events.t, events.kind, events.x, events.v
    after = t >= t_start
    at_stop = np.isclose(x, x_stop, rtol=0, atol=1e-12)
    impacts = [j for j in range(t.size) if after[j] and kinds[j] == "impact" and at_stop[j]]
    v_contact = float(abs(v[impacts[0]])) if impacts else math.nan
    rebounds, height = 0, 0.0
    if impacts:
        end = t_held if t_held is not None else math.inf
        for j in range(impacts[0], t.size):
            if t[j] > end:
                break
            if kinds[j] == "turn":  # the top of a flight off the stop
                rebounds += 1
                height = max(height, abs(x[j] - x_stop))
    held = t_held is not None
    feasible = held and limits.hold_ok
    soft = feasible and v_contact <= v_target
    binding = None
    if not soft:
        binding = limits.binding()
        if binding is None:
            if not held:
                binding = reach_binding or "the armature was not held on the stop"
            else:
                binding = (f"contact speed {v_contact:.3g} m/s above the target "
                           f"{v_target:g} m/s")
    return LandingSummary(kind, v_contact, rebounds, height,
                          (t_held - t_start) if held else math.nan, i_hold, feasible, soft,
                          binding, v_target)


def reach_binding(landing_params: np.ndarray, force_table: np.ndarray, x: float, v: float,
                  i_limit: float) -> str | None:
    """Why the stop is out of reach from ``(x, v)`` even with ``i_limit`` at once, or ``None``.

    ``landing_params``: the packed law (:meth:`LandingLaw.pack`); the
    prediction is the bench law's flight, with the current at the limit at
    once (and kept there while the supply can).
    """
    from . import _landing_law as LL  # compiled on first use, not on import

    L = landing_params.copy()
    L[LL.L_IMAX] = i_limit
    sigma = L[LL.L_DIR]
    d = max(sigma * (L[LL.L_XSTOP] - x), 0.0)
    if LL.flight(L, force_table, d, sigma * v, i_limit, i_limit, math.inf)[0] >= 0.0:
        return None
    return (f"catching force: from x = {x * 1e3:.3f} mm, v = {v:.3f} m/s even "
            f"{i_limit:.2f} A at once cannot pull the armature to the stop against the springs")


@dataclass(frozen=True)
class LandingTrace:
    """The last ``span`` metres before the stop, from the start of the catch on.

    ``t`` (s), ``x`` (m), ``v`` (m/s), ``i_catch`` and ``i_other`` (A): the
    catching and the far coil, ``p_supply`` (W): supply power (on the ideal
    loop the copper-loss estimate ``R i^2`` of the inverted currents);
    ``x_stop`` and ``chain`` (``"ideal"`` or ``"digital"``).
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    i_catch: np.ndarray
    i_other: np.ndarray
    p_supply: np.ndarray
    x_stop: float
    span: float
    chain: str
    kind: str


def landing_trace(result, span: float = 1e-3) -> LandingTrace:
    """The samples of a key-on result's catch within ``span`` of the stop."""
    from .magnet import coil_currents, force_law_from_params

    traj = result.trajectory
    if traj is None or not result.reached:
        raise ParameterError("landing_trace: the key-on result needs its trajectory and a "
                             "target entry (keep_trajectory=True)")
    p = traj.params
    open_stop = result.target == "open"
    x_stop = p["plant.x_max"] if open_stop else p["plant.x_min"]
    digital = hasattr(traj, "i_upper")
    t_start = getattr(result, "t_detect", math.nan)
    if not math.isfinite(t_start):
        t_start = result.t_k
    keep = (traj.t >= t_start) & (np.abs(traj.x - x_stop) <= span)
    if digital:
        iu, il, pw = traj.i_upper[keep], traj.i_lower[keep], traj.supply_power[keep]
    else:
        law = traj._plant.law if traj._plant is not None else force_law_from_params(p)
        split = coil_currents(law, traj.u[keep],
                              traj.x[keep], p["plant.xM"], p["magnet.Imax"])
        iu, il = split.i_upper, split.i_lower
        pw = p["coil.R"] * (iu ** 2 + il ** 2)
    i_catch, i_other = (il, iu) if open_stop else (iu, il)
    kind = result.landing.kind if result.landing is not None else "feedforward"
    return LandingTrace(traj.t[keep], traj.x[keep], traj.v[keep], i_catch, i_other, pw, x_stop,
                        span, "digital" if digital else "ideal", kind)
