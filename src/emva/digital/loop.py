"""The sampled control loop in the event-driven simulator: the public entry point.

:func:`simulate_digital` packs the plant, the chain of Fig. 20 and the key-on
law into arrays (with the checks and packing of :mod:`emva._setup`, shared with
:func:`emva.simulate`), runs the compiled kernel (:mod:`emva.digital._kernel` over
the core :mod:`emva._core`, whose docstrings are the contract) and returns a
:class:`DigitalTrajectory`, whose
fields match the ideal :class:`~emva.simulate.Trajectory` plus the coil
currents and the controller's own samples. :class:`DigitalLoop` keeps the
whole state between calls, so a sweep can change the gain and go on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .. import _landing_law as LL
from .. import _layout as L
from .. import _setup
from .._records import EventLog, StateSample
from ..control import Catch, KeyOnLaw
from ..errors import ParameterError
from ..params import Params
from ..simulate import EVENTS_FIRST, Plant, RunResult, SimulationOptions
from ..target import TargetRegion
from . import _kernel as DK

if TYPE_CHECKING:  # the landing law is built by the analysis layer and passed in
    from ..landing import LandingLaw
from .actuator import ForceTable
from .chain import DigitalChain

__all__ = ["DigitalEventLog", "DigitalLoop", "DigitalOptions", "DigitalTrajectory",
           "simulate_digital", "EVENT_NAMES"]

#: event kinds (one table for every simulator)
EVENT_NAMES = L.EVENT_NAMES
#: the event log of every simulator (``catch_start`` is the bench's own kind)
DigitalEventLog = EventLog


@dataclass(frozen=True)
class DigitalOptions(SimulationOptions):
    """Integrator and safety settings (SI units); as :class:`~emva.SimulationOptions`
    plus ``atol_i`` (A) for the coil currents, and a tighter default ``rtol``
    (the hysteresis switches make many short segments). ``max_events`` is a fixed
    bound of each call here (``None``: ``EVENTS_FIRST``)."""

    rtol: float = 1e-9
    atol_i: float = 1e-8
    max_events: int | None = EVENTS_FIRST


@dataclass(frozen=True)
class ControllerRecord:
    """What the control task saw and did at each sample instant."""

    t: np.ndarray
    x_hat: np.ndarray  # measured position (m)
    v_hat: np.ndarray  # estimated velocity (m/s)
    u_request: np.ndarray  # force requested before saturation (N); 0 during the catch
    iref_upper: np.ndarray  # current references held until the next sample (A)
    iref_lower: np.ndarray
    # soft landing: 0 approach, 1 plan, 2 hold, 3 track; -1 before the catch
    landing_mode: np.ndarray | None = None


@dataclass(frozen=True)
class DigitalTrajectory(RunResult):
    """Result of :func:`simulate_digital`, comparable to the ideal Trajectory.

    ``t, x, v, u`` are the requested samples of the true state (``u`` the net
    magnetic force of the actual currents), ``i_upper, i_lower`` the coil
    currents there; ``events``, ``status``, ``final``, ``stats`` and
    ``entry`` (first entry of the true state into the target) as in the
    ideal result. ``detection`` is the sample at which the controller saw
    its estimate inside the target and started the catch; ``controller`` the
    per-sample record; ``eps`` the dead zone used.
    """

    params: Params
    control: KeyOnLaw
    chain: DigitalChain
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    u: np.ndarray
    i_upper: np.ndarray
    i_lower: np.ndarray
    events: EventLog
    status: str
    final: dict
    stats: dict
    controller: ControllerRecord
    eps: float
    entry: StateSample | None = None
    detection: StateSample | None = None
    seat: StateSample | None = None  # first contact with the catching stop
    t_held: float | None = None
    keyon_current_max: tuple[float, float] = (0.0, 0.0)  # (upper, lower) before the catch
    supply_energy: np.ndarray | None = None  # cumulative supply energy at the samples (J)
    supply_power: np.ndarray | None = None  # supply power at the samples (W)
    # cumulative supply energy and copper loss at the run's start, the catch, the hold and
    # the end; peak current and supply power of this run (emva.energy)
    energy_marks: dict | None = None
    target: TargetRegion | None = None
    catch: Catch | None = None
    _plant: Plant | None = field(default=None, repr=False, compare=False)

    @property
    def currents(self) -> tuple[np.ndarray, np.ndarray]:
        return self.i_upper, self.i_lower

    def to_dict(self, events: bool = True) -> dict:
        out: dict = {"status": self.status, "final": self.final, "stats": self.stats,
                     "eps": self.eps}
        for name in ("entry", "detection", "seat"):
            s = getattr(self, name)
            if s is not None:
                out[name] = s.to_dict()
        if events:
            out["events"] = self.events.records()
        return out


class DigitalLoop:
    """A digital closed loop whose state survives between :meth:`run` calls.

    Build it once (it compiles the plant, the chain and the force table),
    then :meth:`run` advances it to a later time; :meth:`set_gain` changes
    ``K`` for what follows (the sweeps do this).
    """

    def __init__(self, params: Params, control: KeyOnLaw | None = None, *,
                 chain: DigitalChain | None = None, x_init: float | None = None,
                 v_init: float = 0.0, t_start: float = 0.0,
                 target: TargetRegion | None = None, stop_at_target: bool = False,
                 catch: Catch | None = None, options: DigitalOptions | None = None,
                 plant: Plant | None = None, stream: int = 0,
                 landing: LandingLaw | None = None):
        self.params = params
        self.control = control if control is not None else KeyOnLaw.from_params(params)
        self.chain = chain or DigitalChain.from_params(params)
        self.options = options or DigitalOptions()
        self.plant = plant or Plant.from_params(params)
        # the plant's force law, tabulated once per plant (not per loop or gain)
        self.force = self.plant.derived("force_table",
                                        lambda: ForceTable.from_law(self.plant.law))
        self.catch = catch
        self.landing = landing if catch is not None else None
        self.target = _setup.resolve_target(params, target, catch)
        self.stop_at_target = stop_at_target
        self.stream = stream
        self._calls = 0
        x_init, v_init = _setup.check_initial(params, x_init, v_init)
        self.eps = self.chain.dead_zone() if self.control.law != "none" else 0.0
        imax = params["magnet.Imax"]
        iref_max = self.chain.iref_max(imax)
        if iref_max <= 0:
            raise ParameterError(
                f"coil.outer_band = {self.chain.coil.outer_band:g} A leaves no current below "
                f"magnet.Imax = {imax:g} A")
        self.E = self._pack_coil(iref_max)
        self.S = self._pack_sensor()
        self.C = self._pack_control()
        self.L = self._pack_landing(iref_max)
        self.T = _setup.pack_target(self.target, stop_at_target)
        self.B, self.A = self.chain.estimator.coefficients()
        self.O = self.options.pack()
        self.X = self._initial_state(x_init, v_init, float(t_start))
        self.W = self.chain.estimator.initial_state(x_init + self.chain.sensor.offset)

    # -- packing ---------------------------------------------------------------
    def _pack_coil(self, iref_max: float) -> np.ndarray:
        c = self.chain.coil
        e = np.zeros(DK.E_SIZE)
        e[DK.E_R], e[DK.E_LS], e[DK.E_LC], e[DK.E_LG] = c.R, c.L_leak, c.L_c, c.L_g0
        e[DK.E_V], e[DK.E_H], e[DK.E_H2] = c.V, c.band, c.outer_band
        e[DK.E_IREF_MAX] = iref_max
        e[DK.E_ACT] = DK.ACT_COIL if self.chain.actuator == "coil" else DK.ACT_IDEAL
        return e

    def _pack_sensor(self) -> np.ndarray:
        s = self.chain.sensor
        a = np.zeros(DK.S_SIZE)
        a[DK.S_TS], a[DK.S_WC], a[DK.S_SIGMA] = s.sample_period, s.omega, s.noise_std
        a[DK.S_Q], a[DK.S_RANGE], a[DK.S_OFFSET] = s.quantum, s.range, s.offset
        return a

    def _pack_control(self) -> np.ndarray:
        p = self.params
        stop = self.target.stop if self.target is not None else p["target.stop"]
        catch = self.catch if self.target is not None else None
        c = _setup.pack_control(p, self.control, eps=self.eps, stop=stop, catch=catch,
                                size=DK.C_SIZE)
        if catch is not None:
            c[DK.C_CATCH_I] = min(catch.current, p["magnet.Imax"])
            c[DK.C_DET_XC] = self.target.xc
            c[DK.C_DET_RX] = self.target.rx
            c[DK.C_DET_RV] = self.target.rv
        return c

    def landing_lead(self) -> float:
        """Lag of the reading the soft landing compensates (s): half a sample
        (zero-order hold) and the sensor's lag."""
        ch = self.chain
        lag = 0.0 if ch.sensor.omega == 0 else 1.0 / ch.sensor.omega
        return 0.5 * ch.sample_period + lag

    def landing_delay(self) -> float:
        """Lag of the velocity estimate the soft landing compensates (s): the
        estimator's delay at the natural frequency and the reading's lead."""
        return self.chain.estimator_delay(self.params).delay + self.landing_lead()

    def _pack_landing(self, iref_max: float) -> np.ndarray:
        if self.landing is None:
            return np.zeros(LL.L_SIZE)
        self.C[L.C_CATCH] = L.CATCH_SOFT
        d_contact = self.landing.contact_distance or 3.0 * self.chain.sensor.reading_std
        return self.landing.pack(self.params, self.catch.stop, self.force.data, iref_max,
                                 delay=self.landing_delay(), lead=self.landing_lead(),
                                 sample_period=self.chain.sample_period,
                                 instant_current=self.chain.actuator == "ideal",
                                 contact_distance=d_contact)

    def _initial_state(self, x: float, v: float, t0: float) -> np.ndarray:
        p = self.params
        X = np.zeros(DK.X_SIZE)
        on_stop = 0
        if x <= p["plant.x_min"] and v <= 0:
            x, v = p["plant.x_min"], -p["impact.r"] * v
            on_stop = -1 if v == 0 else 0
        elif x >= p["plant.x_max"] and v >= 0:
            x, v = p["plant.x_max"], -p["impact.r"] * v
            on_stop = 1 if v == 0 else 0
        X[DK.X_T], X[DK.X_X], X[DK.X_V] = t0, x, v
        X[DK.X_Z] = x
        X[DK.X_S] = 1 if v > 0 else (-1 if v < 0 else 0)
        X[DK.X_ONSTOP] = on_stop
        kick = self.control.kickoff
        X[DK.X_PHASE] = L.PH_KICK if (kick is not None and kick.duration > 0
                                      and kick.force > 0) else L.PH_KEYON
        X[DK.X_T0] = t0
        X[DK.X_KICK_T0] = t0
        X[DK.X_H] = self.options.h0
        X[DK.X_XHAT] = x
        X[DK.X_LMODE] = LL.MODE_APPROACH
        X[DK.X_ENTERED] = 0.0
        if self.target is not None and self.target.level(x, v) <= 1.0:
            X[DK.X_ENTERED] = 1.0
        return X

    # -- running ---------------------------------------------------------------
    @property
    def t(self) -> float:
        return float(self.X[DK.X_T])

    def set_gain(self, K_new: float) -> None:
        if not (math.isfinite(K_new) and K_new >= 0):
            raise ParameterError(f"K = {K_new:g} N: expected a finite number >= 0")
        self.control = self.control.with_gain(K_new)
        self.C[L.C_K] = K_new
        for name, value in getattr(self.control, "kernel_slots", dict)().items():
            self.C[getattr(L, "C_" + name)] = value  # a strategy's gain may live there

    def run(self, t_end: float, t_eval: np.ndarray | int | None = None) -> DigitalTrajectory:
        """Advance to ``t_end`` and return what happened since the last call."""
        t0 = self.t
        t_end = _setup.check_t_end(t_end, t0)
        t_out = _setup.sample_times(t_eval, t0, t_end)
        ts = self.chain.sample_period
        n_samples = int(math.floor((t_end - t0) / ts)) + 2
        noise = self.chain.sensor.noise(n_samples, stream=self.stream * 100_003 + self._calls)
        self._calls += 1
        out = np.zeros((t_out.size, DK.OUT_SIZE))
        rec = np.zeros((n_samples, DK.R_SIZE))
        ev = _setup.event_buffers(self.options.max_events or EVENTS_FIRST)
        info = _setup.info_array(DK.I_SIZE)
        self._e_start, self._c_start = float(self.X[DK.X_ESUP]), float(self.X[DK.X_ECU])
        for i in (DK.I_TDET, DK.I_XDET, DK.I_VDET, DK.I_TSEAT, DK.I_VSEAT, DK.I_THELD,
                  DK.I_ESUP_DET, DK.I_ECU_DET, DK.I_ESUP_HELD, DK.I_ECU_HELD):
            info[i] = np.nan
        status = DK.digital_kernel(
            self.plant.P, self.force.data, self.E, self.S, self.C, self.L, self.T, self.O,
            self.B,
            self.A, self.X, self.W, noise, t_end, t_out, out, rec, *ev, info)
        return self._result(status, t_out, out, rec, ev, info)

    def _result(self, status, t_out, out, rec, ev, info):
        n_out, n_rec = int(info[L.I_NOUT]), int(info[DK.I_NREC])
        events = EventLog.from_buffers(int(info[L.I_NEVENTS]), *ev)
        r = rec[:n_rec]
        controller = ControllerRecord(r[:, DK.R_T].copy(), r[:, DK.R_XHAT].copy(),
                                      r[:, DK.R_VHAT].copy(), r[:, DK.R_UREQ].copy(),
                                      r[:, DK.R_IREF_U].copy(), r[:, DK.R_IREF_L].copy(),
                                      r[:, DK.R_LMODE].astype(int))
        o = out[:n_out]
        X = self.X
        held = info[DK.I_THELD]
        marks = {"e_start": self._e_start, "e_catch": float(info[DK.I_ESUP_DET]),
                 "e_held": float(info[DK.I_ESUP_HELD]), "e_end": float(X[DK.X_ESUP]),
                 "copper_start": self._c_start, "copper_end": float(X[DK.X_ECU]),
                 "i_peak": float(info[DK.I_I_PEAK]), "p_peak": float(info[DK.I_P_PEAK])}
        return DigitalTrajectory(
            params=self.params, control=self.control, chain=self.chain,
            t=t_out[:n_out].copy(), x=o[:, L.OUT_X].copy(), v=o[:, L.OUT_V].copy(),
            u=o[:, DK.OUT_U].copy(), i_upper=o[:, DK.OUT_IU].copy(),
            i_lower=o[:, DK.OUT_IL].copy(), events=events, status=L.STATUS_NAMES[status],
            final={"t": float(X[DK.X_T]), "x": float(X[DK.X_X]), "v": float(X[DK.X_V]),
                   "i_upper": float(X[DK.X_IU]), "i_lower": float(X[DK.X_IL])},
            stats={"steps": int(info[L.I_NSTEPS]), "rejected": int(info[L.I_NREJECT]),
                   "rhs_evaluations": int(info[L.I_NRHS]), "events": len(events),
                   "samples": int(info[DK.I_NSAMPLES]),
                   "coil_switches": int(info[DK.I_NSWITCH])},
            controller=controller, eps=self.eps,
            entry=StateSample.or_none(info[L.I_TK], info[L.I_XK], info[L.I_VK]),
            detection=StateSample.or_none(info[DK.I_TDET], info[DK.I_XDET], info[DK.I_VDET]),
            seat=StateSample.or_none(info[DK.I_TSEAT], self.catch_x(), info[DK.I_VSEAT]),
            t_held=None if math.isnan(held) else float(held),
            keyon_current_max=(float(info[DK.I_IU_MAX]), float(info[DK.I_IL_MAX])),
            supply_energy=o[:, DK.OUT_ESUP].copy(), supply_power=o[:, DK.OUT_PSUP].copy(),
            energy_marks=marks,
            target=self.target, catch=self.catch, _plant=self.plant,
        )

    def catch_x(self) -> float:
        if self.catch is None:
            return math.nan
        return self.params["plant.x_max" if self.catch.stop == "open" else "plant.x_min"]


def simulate_digital(
    params: Params,
    control: KeyOnLaw | None = None,
    *,
    chain: DigitalChain | None = None,
    x_init: float | None = None,
    v_init: float = 0.0,
    t_start: float = 0.0,
    t_end: float = 0.5,
    t_eval: np.ndarray | int | None = None,
    target: TargetRegion | None = None,
    stop_at_target: bool = False,
    catch: Catch | None = None,
    options: DigitalOptions | None = None,
    plant: Plant | None = None,
    landing: LandingLaw | None = None,
) -> DigitalTrajectory:
    """Simulate the sampled closed loop of Fig. 20 from ``(x_init, v_init)``.

    Same signature as :func:`~emva.simulate` plus ``chain`` (default: the
    parameter set's ``[sensor]`` and ``[coil]`` sections, coil actuation);
    with ``landing`` the catch is the soft-landing law instead of the
    feed-forward current.
    """
    loop = DigitalLoop(params, control, chain=chain, x_init=x_init, v_init=v_init,
                       t_start=t_start, target=target, stop_at_target=stop_at_target,
                       catch=catch, options=options, plant=plant, landing=landing)
    return loop.run(t_end, t_eval)

