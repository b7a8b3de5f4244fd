"""Exact event-driven simulation of the EMVA: the public entry point.

:func:`simulate` packs a parameter set, a control law, an optional target
region and catch into arrays, runs the compiled kernel (:mod:`emva._kernel`,
whose docstring is the contract) and returns a :class:`Trajectory`.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import _kernel as K
from .control import Catch, KeyOnLaw
from .errors import ParameterError
from .landing import LandingLaw
from .magnet import ForceLaw, GapCurve, force_law_from_params
from .params import Params
from .target import TargetRegion

__all__ = ["EventLog", "SimulationOptions", "Trajectory", "simulate", "Plant"]

#: distance to the stop within which the ideal loop's soft landing holds at rest (m)
IDEAL_CONTACT = 10e-6


@dataclass(frozen=True)
class SimulationOptions:
    """Integrator and safety settings (SI units).

    ``rtol``, ``atol_x``, ``atol_v``: error tolerances of the Dormand-Prince
    steps; ``h_max``: largest step; ``event_tol``: time accuracy of event
    location; ``zeno_v``: rebound speed below which an accumulation of
    impacts is summed in closed form; ``max_steps`` and ``max_events`` bound
    the run, which then ends with that status.
    """

    rtol: float = 1e-8
    atol_x: float = 1e-12
    atol_v: float = 1e-9
    h_max: float = 2e-4
    h0: float = 1e-6
    max_steps: int = 5_000_000
    max_events: int = 200_000
    event_tol: float = 1e-12
    zeno_v: float = 1e-6
    stop_when_held: bool = True

    def pack(self, fields: tuple[str, ...] = K.OPTION_FIELDS) -> np.ndarray:
        """The options as the kernel's array, one slot per field name."""
        return np.array([float(getattr(self, name)) for name in fields])


@dataclass(frozen=True)
class Plant:
    """A parameter set compiled into the kernel's arrays (reuse it in sweeps)."""

    params: Params
    P: np.ndarray
    bound: np.ndarray  # F(Imax, g)
    law: ForceLaw  # built once: a tabulated map is read and fitted here only

    @classmethod
    def from_params(cls, params: Params) -> Plant:
        p = np.zeros(K.P_SIZE)
        p[K.P_M] = params["plant.m"]
        p[K.P_K] = params["plant.k"]
        p[K.P_X0] = params.x0
        p[K.P_XMIN] = params["plant.x_min"]
        p[K.P_XMAX] = params["plant.x_max"]
        p[K.P_FC] = params["friction.Fc"]
        p[K.P_FS] = params["friction.Fs"]
        p[K.P_VS] = params["friction.vs"]
        p[K.P_DELTA] = params["friction.delta"]
        p[K.P_B] = params["friction.b"]
        p[K.P_R] = params["impact.r"]
        p[K.P_XM] = params["plant.xM"]
        law = force_law_from_params(params)
        plant = cls(params, p, np.zeros(0), law)
        return replace(plant, bound=plant.gap_curve(params["magnet.Imax"]).data)

    def gap_curve(self, current: float) -> GapCurve:
        """Force of one magnet at ``current`` against its gap, over the stroke."""
        g_range = (self.params["plant.xM"] - self.params["plant.x_max"],
                   self.params["plant.x_max"])
        return self.law.gap_curve(current, g_range)

    def force_bounds(self, x) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` bounds of the net force at ``x`` (eq. (2))."""
        x = np.asarray(x, dtype=float)
        curve = GapCurve(self.bound)
        return -curve(x).reshape(x.shape), curve(self.params["plant.xM"] - x).reshape(x.shape)


@dataclass(frozen=True)
class EventLog:
    """Every event of a run, in time order: ``t``, ``kind``, ``x``, ``v``.

    For impacts ``v`` is the incoming velocity; for the other kinds the
    state just after the event.
    """

    t: np.ndarray
    code: np.ndarray
    x: np.ndarray
    v: np.ndarray

    @property
    def kind(self) -> list[str]:
        return [K.EVENT_NAMES[c] for c in self.code]

    def __len__(self) -> int:
        return int(self.t.size)

    def of_kind(self, *kinds: str) -> EventLog:
        codes = [K.EVENT_NAMES.index(k) for k in kinds]
        m = np.isin(self.code, codes)
        return EventLog(self.t[m], self.code[m], self.x[m], self.v[m])

    def records(self) -> list[dict]:
        return [{"t": float(t), "kind": K.EVENT_NAMES[c], "x": float(x), "v": float(v)}
                for t, c, x, v in zip(self.t, self.code, self.x, self.v, strict=True)]


@dataclass(frozen=True)
class TargetEntry:
    t: float
    x: float
    v: float


@dataclass(frozen=True)
class Trajectory:
    """Result of :func:`simulate`.

    ``t, x, v, u`` are the requested samples (``u`` the applied net force);
    ``events`` the full event log; ``status`` one of ``completed`` (moving at
    ``t_end``), ``rest`` (stuck), ``held`` (resting on a stop), ``target``
    (stopped at the target entry), ``max_steps``, ``max_events``,
    ``step_size_underflow``; ``entry`` the first entry into the target.
    """

    params: Params
    control: KeyOnLaw
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    u: np.ndarray
    events: EventLog
    status: str
    final: dict
    stats: dict
    entry: TargetEntry | None = None
    target: TargetRegion | None = None
    catch: Catch | None = None
    _plant: Plant | None = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        return self.status in ("completed", "rest", "held", "target")

    def force_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        plant = self._plant or Plant.from_params(self.params)
        return plant.force_bounds(self.x)

    def to_dict(self, events: bool = True) -> dict:
        out = {"status": self.status, "final": self.final, "stats": self.stats}
        if self.entry is not None:
            out["entry"] = {"t": self.entry.t, "x": self.entry.x, "v": self.entry.v}
        if events:
            out["events"] = self.events.records()
        return out

    def to_csv(self, path: str | Path) -> None:
        """Samples as CSV: t (s), x (m), v (m/s), u (N)."""
        with Path(path).open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t", "x", "v", "u"])
            for row in zip(self.t, self.x, self.v, self.u, strict=True):
                w.writerow([repr(float(c)) for c in row])

    def plot(self, path: str | Path | None = None):
        from .plotting import plot_trajectory

        return plot_trajectory(self, path)


def _pack_control(params: Params, control: KeyOnLaw, catch: Catch | None,
                  target_stop: str, soft: bool = False) -> np.ndarray:
    c = np.zeros(K.C_SIZE)
    c[K.C_LAW] = {"none": K.LAW_NONE, "paper": K.LAW_PAPER, "energy": K.LAW_ENERGY}[control.law]
    c[K.C_K] = control.K
    c[K.C_EPS] = control.eps
    x_stop = params["plant.x_max"] if target_stop == "open" else params["plant.x_min"]
    c[K.C_ESTAR] = 0.5 * params["plant.k"] * (x_stop - params.x0) ** 2
    if control.kickoff is not None and control.kickoff.duration > 0:
        c[K.C_KICK_T] = control.kickoff.duration
        c[K.C_KICK_F] = control.kickoff.force
        c[K.C_KICK_DIR] = 1.0 if control.kickoff.direction == "open" else -1.0
        c[K.C_KICK_N] = control.kickoff.pulses
    c[K.C_SATURATE] = 1.0 if control.saturate else 0.0
    if catch is not None:
        c[K.C_CATCH] = K.CATCH_SOFT if soft else K.CATCH_FEEDFORWARD
        c[K.C_CATCH_DIR] = 1.0 if catch.stop == "open" else -1.0
    return c


def _check_initial(params: Params, x_init: float, v_init: float) -> None:
    lo, hi = params["plant.x_min"], params["plant.x_max"]
    if not math.isfinite(x_init) or not lo <= x_init <= hi:
        raise ParameterError(
            f"x_init = {x_init:g} m lies outside the stroke [{lo:g}, {hi:g}] m "
            f"(positions are in metres, measured from the upper core)")
    if not math.isfinite(v_init) or abs(v_init) > 100:
        raise ParameterError(f"v_init = {v_init:g} m/s: expected a finite speed below 100 m/s")


def simulate(
    params: Params,
    control: KeyOnLaw | None = None,
    *,
    x_init: float | None = None,
    v_init: float = 0.0,
    t_start: float = 0.0,
    t_end: float = 0.5,
    t_eval: np.ndarray | int | None = None,
    target: TargetRegion | None = None,
    stop_at_target: bool = False,
    catch: Catch | None = None,
    options: SimulationOptions | None = None,
    plant: Plant | None = None,
    landing: LandingLaw | None = None,
) -> Trajectory:
    """Simulate the closed loop from ``(x_init, v_init)`` to ``t_end``.

    ``control`` defaults to the parameter set's key-on law (with kick-off);
    pass :data:`emva.control.OPEN_LOOP` for the free valve. ``t_eval`` is an
    array of sample times or a number of uniform samples; events are always
    logged. With ``target`` the first entry is located as an event; with
    ``catch`` the catch starts there (see :class:`~emva.control.Catch`);
    with ``landing`` too, the catch is that soft-landing law instead of the
    feed-forward current.
    """
    options = options or SimulationOptions()
    control = control if control is not None else KeyOnLaw.from_params(params)
    plant = plant or Plant.from_params(params)
    x_init = params.x0 if x_init is None else float(x_init)
    _check_initial(params, x_init, float(v_init))
    if not (math.isfinite(t_end) and t_end >= t_start):
        raise ParameterError(f"t_end = {t_end:g} s: expected a finite time >= {t_start:g} s")
    if catch is not None and target is None:
        target = TargetRegion.from_params(params, catch.stop)
    if t_eval is None:
        t_out = np.zeros(0)
    elif isinstance(t_eval, int | np.integer):
        t_out = np.linspace(t_start, t_end, int(t_eval))
    else:
        t_out = np.atleast_1d(np.asarray(t_eval, dtype=float))
        if not np.all(np.isfinite(t_out)):
            raise ParameterError("t_eval: sample times must be finite numbers")
        if t_out.size and np.any(np.diff(t_out) < 0):
            raise ParameterError("t_eval: sample times must be sorted")
        if t_out.size and (t_out[0] < t_start or t_out[-1] > t_end):
            raise ParameterError(
                f"t_eval: sample times must lie in [t_start, t_end] = [{t_start:g}, {t_end:g}] s")
    target_stop = (target.stop if target is not None
                   else (catch.stop if catch is not None else params["target.stop"]))
    soft = catch is not None and landing is not None
    C = _pack_control(params, control, catch, target_stop, soft)
    T = np.zeros(K.T_SIZE)
    if target is not None:
        T[K.T_ON] = 1.0
        T[K.T_XC], T[K.T_RX], T[K.T_RV] = target.xc, target.rx, target.rv
        T[K.T_TERMINAL] = 1.0 if stop_at_target else 0.0
    catch_curve = (plant.gap_curve(catch.current).data if catch is not None else plant.bound)
    if soft:  # the kernel reads the landing law's parameters in place of the curve
        catch_curve = landing.pack(params, catch.stop, np.zeros(1), params["magnet.Imax"],
                                   contact_distance=landing.contact_distance or IDEAL_CONTACT)
    n = t_out.size
    out_x, out_v, out_u = np.zeros(n), np.zeros(n), np.zeros(n)
    # The event buffer is sized for the expected count (a few per half
    # period); a run that fills it is redone once with the full allowance.
    guess = 512 + int(4000.0 * (t_end - t_start))
    for m in (min(guess, options.max_events), options.max_events):
        ev_t, ev_kind = np.zeros(m), np.zeros(m, dtype=np.int64)
        ev_x, ev_v = np.zeros(m), np.zeros(m)
        info = np.zeros(K.I_SIZE)
        status = K.simulate_kernel(plant.P, C, T, options.pack(), plant.bound, catch_curve,
                                   x_init, float(v_init), float(t_start), float(t_end), t_out,
                                   out_x, out_v, out_u, ev_t, ev_kind, ev_x, ev_v, info)
        if status != K.ST_MAX_EVENTS:
            break
    ne = int(info[K.I_NEVENTS])
    n_out = int(info[K.I_NOUT])
    events = EventLog(ev_t[:ne].copy(), ev_kind[:ne].copy(), ev_x[:ne].copy(), ev_v[:ne].copy())
    entry = None
    if not math.isnan(info[K.I_TK]):
        entry = TargetEntry(float(info[K.I_TK]), float(info[K.I_XK]), float(info[K.I_VK]))
    return Trajectory(
        params=params, control=control,
        t=t_out[:n_out], x=out_x[:n_out], v=out_v[:n_out], u=out_u[:n_out],
        events=events, status=K.STATUS_NAMES[status],
        final={"t": float(info[K.I_T]), "x": float(info[K.I_X]), "v": float(info[K.I_V])},
        stats={"steps": int(info[K.I_NSTEPS]), "rejected": int(info[K.I_NREJECT]),
               "rhs_evaluations": int(info[K.I_NRHS]), "events": ne},
        entry=entry, target=target, catch=catch, _plant=plant,
    )
