"""Exact event-driven simulation of the EMVA: the public entry point.

:func:`simulate` packs a parameter set, a control law, an optional target
region and catch into arrays (the checks and packing every simulator shares
are in :mod:`emva._setup`), runs the compiled kernel (:mod:`emva._kernel`
over the core :mod:`emva._core`, whose docstrings are the contract) and
returns a :class:`Trajectory`. The kernel is imported, and so compiled or
loaded from Numba's cache, on the first run, not on import.
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _layout as L
from . import _setup
from ._records import EventLog, StateSample
from .control import Catch, KeyOnLaw
from .magnet import ForceLaw, GapCurve, force_law_from_params
from .params import Params
from .target import TargetRegion

if TYPE_CHECKING:  # the landing law's module loads the compiler
    from .landing import LandingLaw

__all__ = ["EventLog", "SimulationOptions", "StateSample", "Trajectory", "simulate", "Plant"]

#: the first entry into the target region (a state sample)
TargetEntry = StateSample

#: distance to the stop within which the ideal loop's soft landing holds at rest (m)
IDEAL_CONTACT = 10e-6


#: the events a run logs before its event rate decides whether the log grows
#: (``SimulationOptions.max_events = None``)
EVENTS_FIRST = 200_000


def grown_event_count(ev_t: np.ndarray, t_start: float, t_end: float,
                      max_steps: int) -> int:
    """The event count a run that filled the log ``ev_t`` needs to reach ``t_end`` at
    the rate of the log's last quarter (at least twice the log, so the reruns cost at
    most as much again as the last), or 0 when the events accumulate: the last quarter
    took no time or less than half the time of the one before (the events come ever
    faster), or the events still to come at that rate exceed ``max_steps`` (each takes
    at least one step, so such a run would end at the step budget anyway)."""
    m = ev_t.size
    q = m // 4
    t_f = float(ev_t[m - 1])
    span = t_f - float(ev_t[m - 1 - q])
    before = float(ev_t[m - 1 - q]) - float(ev_t[m - 1 - 2 * q])
    if q == 0 or not (span > 0.0 and span >= 0.5 * before):
        return 0
    more = (t_end - t_f) / span * q
    if not m + more <= max_steps:
        return 0
    return int(max(2 * m, 1.25 * (m + more)))


@dataclass(frozen=True)
class SimulationOptions:
    """Integrator and safety settings (SI units).

    ``rtol``, ``atol_x``, ``atol_v``: error tolerances of the Dormand-Prince
    steps; ``h_max``: largest step; ``event_tol``: time accuracy of event
    location; ``zeno_v``: rebound speed below which an accumulation of
    impacts is summed in closed form; ``max_steps`` and ``max_events`` bound
    the run, which then ends with that status. ``max_events = None`` (the
    default) sizes the event log for the run: it holds :data:`EVENTS_FIRST`
    events and grows while they come at a steady rate (a limit cycle that keeps
    producing events until ``t_end`` completes), as long as the events still to
    come at that rate fit in ``max_steps`` (every event takes a step); events
    that accumulate, ever closer in time, end the run at ``max_events``.
    """

    rtol: float = 1e-8
    atol_x: float = 1e-12
    atol_v: float = 1e-9
    h_max: float = 2e-4
    h0: float = 1e-6
    max_steps: int = 5_000_000
    max_events: int | None = None
    event_tol: float = 1e-12
    zeno_v: float = 1e-6
    stop_when_held: bool = True

    def pack(self) -> np.ndarray:
        """The options as the kernels' array, one slot per field of ``OPTION_FIELDS``
        (a field this class lacks, such as ``atol_i`` here, packs as 0)."""
        return np.array([float(getattr(self, name, 0.0) or 0.0) for name in L.OPTION_FIELDS])


@dataclass(frozen=True)
class Plant:
    """A parameter set compiled into the kernel's arrays (reuse it in sweeps)."""

    params: Params
    P: np.ndarray
    bound: np.ndarray  # F(Imax, g)
    law: ForceLaw  # built once: a tabulated map is read and fitted here only
    _derived: dict = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_params(cls, params: Params) -> Plant:
        p = np.zeros(L.P_SIZE)
        p[L.P_M] = params["plant.m"]
        p[L.P_K] = params["plant.k"]
        p[L.P_X0] = params.x0
        p[L.P_XMIN] = params["plant.x_min"]
        p[L.P_XMAX] = params["plant.x_max"]
        p[L.P_FC] = params["friction.Fc"]
        p[L.P_FS] = params["friction.Fs"]
        p[L.P_VS] = params["friction.vs"]
        p[L.P_DELTA] = params["friction.delta"]
        p[L.P_B] = params["friction.b"]
        p[L.P_R] = params["impact.r"]
        p[L.P_XM] = params["plant.xM"]
        law = force_law_from_params(params)
        plant = cls(params, p, np.zeros(0), law)
        return replace(plant, bound=plant.gap_curve(params["magnet.Imax"]).data)

    def derived(self, name: str, build: Callable[[], Any]) -> Any:
        """What a simulator builds from this plant once (a force table, say), kept here."""
        if name not in self._derived:
            self._derived[name] = build()
        return self._derived[name]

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


class RunResult:
    """What every simulator's result offers beyond its fields (``status``, ``params``,
    ``x`` and the plant it ran on)."""

    status: str
    params: Params
    x: np.ndarray
    _plant: Plant | None

    @property
    def ok(self) -> bool:
        """Ended as the physics ends: not at a step, event or step-size limit."""
        return self.status in ("completed", "rest", "held", "target")

    def force_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` bounds of the net force along the samples."""
        plant = self._plant or Plant.from_params(self.params)
        return plant.force_bounds(self.x)


@dataclass(frozen=True)
class Trajectory(RunResult):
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
    entry: StateSample | None = None
    target: TargetRegion | None = None
    catch: Catch | None = None
    _plant: Plant | None = field(default=None, repr=False, compare=False)

    def to_dict(self, events: bool = True) -> dict:
        out = {"status": self.status, "final": self.final, "stats": self.stats}
        if self.entry is not None:
            out["entry"] = self.entry.to_dict()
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
    from . import _kernel as K  # compiled or loaded from the cache on the first run

    options = options or SimulationOptions()
    control = control if control is not None else KeyOnLaw.from_params(params)
    plant = plant or Plant.from_params(params)
    x_init, v_init = _setup.check_initial(params, x_init, v_init)
    t_start = float(t_start)
    t_end = _setup.check_t_end(t_end, t_start)
    t_out = _setup.sample_times(t_eval, t_start, t_end)
    target = _setup.resolve_target(params, target, catch)
    target_stop = (target.stop if target is not None
                   else (catch.stop if catch is not None else params["target.stop"]))
    C = _setup.pack_control(params, control, eps=control.eps, stop=target_stop, catch=catch,
                            size=K.C_SIZE)
    C[K.C_SATURATE] = 1.0 if control.saturate else 0.0
    soft = catch is not None and landing is not None
    if soft:
        C[L.C_CATCH] = L.CATCH_SOFT
    T = _setup.pack_target(target, stop_at_target)
    catch_curve = (plant.gap_curve(catch.current).data if catch is not None else plant.bound)
    if soft:  # the kernel reads the landing law's parameters in place of the curve
        catch_curve = landing.pack(params, catch.stop, np.zeros(1), params["magnet.Imax"],
                                   contact_distance=landing.contact_distance or IDEAL_CONTACT)
    out = np.zeros((t_out.size, K.OUT_SIZE))
    # The event buffer is sized for the expected count (a few per half
    # period); a run that fills it is redone with the full allowance, and without
    # a fixed max_events with the log its steady event rate needs (grown_event_count).
    allowance = options.max_events if options.max_events is not None else EVENTS_FIRST
    guess = 512 + int(4000.0 * (t_end - t_start))
    m = min(guess, allowance)
    while True:
        ev = _setup.event_buffers(m)
        info = _setup.info_array(K.I_SIZE)
        status = K.simulate_kernel(plant.P, C, T, options.pack(), plant.bound, catch_curve,
                                   x_init, v_init, t_start, t_end, t_out, out, *ev, info)
        if status != L.ST_MAX_EVENTS:
            break
        if m < allowance:
            m = allowance
        elif options.max_events is None:
            m = grown_event_count(ev[0], t_start, t_end, options.max_steps)
            if m == 0:
                break
        else:
            break
    n_out = int(info[L.I_NOUT])
    events = EventLog.from_buffers(int(info[L.I_NEVENTS]), *ev)
    return Trajectory(
        params=params, control=control,
        t=t_out[:n_out], x=out[:n_out, L.OUT_X].copy(), v=out[:n_out, L.OUT_V].copy(),
        u=out[:n_out, K.OUT_U].copy(), events=events, status=L.STATUS_NAMES[status],
        final={"t": float(info[L.I_T]), "x": float(info[L.I_X]), "v": float(info[L.I_V])},
        stats={"steps": int(info[L.I_NSTEPS]), "rejected": int(info[L.I_NREJECT]),
               "rhs_evaluations": int(info[L.I_NRHS]), "events": len(events)},
        entry=StateSample.or_none(info[L.I_TK], info[L.I_XK], info[L.I_VK]),
        target=target, catch=catch, _plant=plant,
    )
