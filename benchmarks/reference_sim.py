"""Plain reference simulator of the EMVA closed loop, for the benchmark and the tests.

It integrates the same hybrid model as :func:`emva.simulate` (model.md §1,
eqs. (1)-(5), (16)-(17), (20)), written for reading rather than speed and
without any code of the compiled kernel: every smooth segment is one call of
:func:`scipy.integrate.solve_ivp` with terminal event functions, and the
discrete transitions are a Python loop.

The rules, stated once:

* Between events the discrete state is frozen: the direction of motion
  ``s`` (+1, -1, or 0 at rest), whether the control force is saturated, and
  the kick-off pulse in force. Friction is the Stribeck law of the direction
  ``s``, continued smoothly past ``v = 0`` so that a step straddling the
  turning point sees a smooth vector field.
* Control: during the kick-off (``t < T_ko``, or ``2 T_ko`` for two pulses)
  the request is the pulse force, whatever the motion; afterwards
  ``u = K s`` (eq. (16)). When saturation is on, the applied force is the
  request clipped to ``[-F(Imax, x), F(Imax, xM - x)]`` with
  ``F(i, g) = a i^2 / (g + g0)^2`` (eqs. (2), (17)). Crossing that bound is
  an event.
* Velocity zero (a turning point) and rest decide by the Filippov rule: with
  ``F+`` and ``F-`` the spring plus the applied control force on each side
  of ``v = 0``, motion towards ``+`` is possible when ``F+ > Fs`` and
  towards ``-`` when ``F- < -Fs`` (never into a stop the armature rests
  on); when both are possible it moves towards the sign of ``F+ + F-`` and
  stays if that is zero; when neither is, it sticks.
* An impact at a stop maps ``v+ = -r v-``. A grazing impact (past the stop
  and back within one step, so the event function changes sign twice) is
  caught where it must show: a turning point beyond the stop. When the rebound speed is below
  ``zeno_v`` and the net force holds the armature against the stop, the
  remaining accumulation of impacts is summed in closed form (constant
  acceleration, geometric series of flight times) and it rests on the stop.
* At rest nothing changes until the next time event (end of a kick-off
  pulse, or the end of the run).

Only the inverse-square force law and the ``paper`` / ``none`` control laws
without dead zone are covered: that is what the tests and the benchmark use.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from emva.params import Params

__all__ = [
    "Controller",
    "Model",
    "RefEvent",
    "RefResult",
    "simulate_reference",
    "turning_points",
]

TURN_KINDS = ("turn", "stick")


@dataclass(frozen=True)
class Model:
    """The plant of eq. (1) with its friction, force law and stops (SI units)."""

    m: float
    k: float
    xM: float
    x_min: float
    x_max: float
    Fc: float
    Fs: float
    vs: float
    delta: float
    b: float
    r: float
    a: float
    g0: float
    Imax: float

    @classmethod
    def from_params(cls, params: Params) -> Model:
        if params["magnet.law"] != "inverse_square":
            raise ValueError("the reference simulator covers the inverse-square force law only")
        return cls(
            m=params["plant.m"], k=params["plant.k"], xM=params["plant.xM"],
            x_min=params["plant.x_min"], x_max=params["plant.x_max"],
            Fc=params["friction.Fc"], Fs=params["friction.Fs"], vs=params["friction.vs"],
            delta=params["friction.delta"], b=params["friction.b"], r=params["impact.r"],
            a=params["magnet.a"], g0=params["magnet.g0"], Imax=params["magnet.Imax"],
        )

    @property
    def x0(self) -> float:
        return 0.5 * self.xM

    def magnet_force(self, i: float, gap: float) -> float:
        """Force of one magnet, eq. (3) with the inverse-square law."""
        return self.a * i * i / (gap + self.g0) ** 2

    def max_force_towards(self, direction: int, x: float) -> float:
        """Largest force the coils can exert towards ``direction`` at ``x`` (eq. (2))."""
        if direction > 0:  # opening: lower coil, gap xM - x
            return self.magnet_force(self.Imax, self.xM - x)
        return self.magnet_force(self.Imax, x)  # closing: upper coil, gap x

    def friction(self, s: int, v: float) -> float:
        """Stribeck friction (4) while moving in direction ``s``.

        ``exp(-|v/vs|^delta)`` is continued past ``v = 0`` as
        ``exp(-sign(w) |w|^delta)`` with ``w = s v / vs``, smooth for delta = 1.
        """
        w = s * v / self.vs
        q = abs(w) ** self.delta
        arg = min(-q if w >= 0.0 else q, 50.0)
        return s * (self.Fc + (self.Fs - self.Fc) * math.exp(arg)) + self.b * v

    def energy(self, x: float, v: float) -> float:
        """Mechanical energy, eq. (9)."""
        return 0.5 * self.m * v * v + 0.5 * self.k * (x - self.x0) ** 2


@dataclass(frozen=True)
class Controller:
    """``u = K s`` after an open-loop kick-off, saturated or not."""

    K: float
    closed_loop: bool
    saturate: bool
    kick_duration: float = 0.0
    kick_force: float = 0.0
    kick_sign: float = 1.0
    kick_pulses: int = 0

    @classmethod
    def from_law(cls, law: Any) -> Controller:
        """From an :class:`emva.KeyOnLaw` (law ``paper`` or ``none``, no dead zone)."""
        if law.law not in ("paper", "none") or law.eps != 0.0:
            raise ValueError("the reference simulator covers u = K sgn(v) without dead zone")
        kick = law.kickoff
        if kick is None or kick.duration <= 0.0:
            return cls(K=law.K, closed_loop=law.law == "paper", saturate=law.saturate)
        return cls(K=law.K, closed_loop=law.law == "paper", saturate=law.saturate,
                   kick_duration=kick.duration, kick_force=kick.force,
                   kick_sign=1.0 if kick.direction == "open" else -1.0,
                   kick_pulses=kick.pulses)

    @property
    def kick_end(self) -> float:
        return self.kick_duration * self.kick_pulses

    def time_events(self) -> list[float]:
        """Instants where the request changes for reasons other than the motion."""
        return [self.kick_duration * (j + 1) for j in range(self.kick_pulses)]

    def request(self, t: float, s: int) -> float:
        """Requested net force (before saturation) at time ``t`` moving towards ``s``."""
        if t < self.kick_end:
            sign = self.kick_sign if t < self.kick_duration else -self.kick_sign
            return sign * self.kick_force
        if not self.closed_loop or s == 0:
            return 0.0
        return self.K * s


def is_saturated(model: Model, ctrl: Controller, request: float, x: float) -> bool:
    if not ctrl.saturate or request == 0.0:
        return False
    direction = 1 if request > 0.0 else -1
    return abs(request) > model.max_force_towards(direction, x)


def applied_force(model: Model, request: float, x: float, saturated: bool) -> float:
    if not saturated or request == 0.0:
        return request
    direction = 1 if request > 0.0 else -1
    return direction * model.max_force_towards(direction, x)


def filippov_direction(model: Model, ctrl: Controller, t: float, x: float,
                       on_stop: int) -> int:
    """Direction the armature at rest at ``x`` takes: +1, -1, or 0 (it sticks)."""

    def net_force(side: int) -> float:
        req = ctrl.request(t, side)
        u = applied_force(model, req, x, is_saturated(model, ctrl, req, x))
        return -model.k * (x - model.x0) + u

    f_plus, f_minus = net_force(+1), net_force(-1)
    can_open = f_plus > model.Fs and on_stop != +1
    can_close = f_minus < -model.Fs and on_stop != -1
    if can_open and can_close:
        total = f_plus + f_minus
        return 1 if total > 0.0 else (-1 if total < 0.0 else 0)
    if can_open:
        return 1
    if can_close:
        return -1
    return 0


@dataclass(frozen=True)
class RefEvent:
    t: float
    kind: str
    x: float
    v: float  # incoming velocity for impacts, the state after the event otherwise


@dataclass
class RefResult:
    events: list[RefEvent]
    status: str
    final: dict[str, float]
    stats: dict[str, int] = field(default_factory=dict)

    def of_kind(self, *kinds: str) -> list[RefEvent]:
        return [e for e in self.events if e.kind in kinds]


def turning_points(events: Any) -> tuple[np.ndarray, np.ndarray]:
    """Times and positions of the ``turn``/``stick`` events of either simulator."""
    if isinstance(events, RefResult):
        chosen = events.of_kind(*TURN_KINDS)
        return (np.array([e.t for e in chosen]), np.array([e.x for e in chosen]))
    log = events.of_kind(*TURN_KINDS)  # an emva EventLog
    return np.asarray(log.t), np.asarray(log.x)


EventFunction = Callable[[float, np.ndarray], float]


def segment(model: Model, ctrl: Controller, s: int, req: float, sat: bool
            ) -> tuple[Callable[[float, np.ndarray], list[float]], list[EventFunction],
                       list[str]]:
    """Vector field and terminal event functions of one segment (state frozen)."""

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        u = applied_force(model, req, y[0], sat)
        return [y[1], (-model.k * (y[0] - model.x0) - model.friction(s, y[1]) + u) / model.m]

    def turn(_t: float, y: np.ndarray) -> float:
        return y[1]

    def impact(_t: float, y: np.ndarray) -> float:
        return y[0] - (model.x_max if s > 0 else model.x_min)

    turn.terminal = True  # type: ignore[attr-defined]
    turn.direction = -s  # type: ignore[attr-defined]  # v falls to 0 from the side s
    impact.terminal = True  # type: ignore[attr-defined]
    impact.direction = s  # type: ignore[attr-defined]
    funcs: list[EventFunction] = [turn, impact]
    kinds = ["turn", "impact"]
    if ctrl.saturate and req != 0.0:
        d = 1 if req > 0.0 else -1

        def bound(_t: float, y: np.ndarray) -> float:
            return abs(req) - model.max_force_towards(d, y[0])

        bound.terminal = True  # type: ignore[attr-defined]
        bound.direction = -1 if sat else 1  # type: ignore[attr-defined]
        funcs.append(bound)
        kinds.append("saturation")
    return rhs, funcs, kinds


def crossing(t: float, dense: Callable[[float], np.ndarray], level: float) -> float:
    return float(dense(t)[0]) - level


def simulate_reference(
    params: Params,
    law: Any,
    *,
    x_init: float | None = None,
    v_init: float = 0.0,
    t_end: float = 0.5,
    method: str = "DOP853",
    rtol: float = 1e-11,
    atol_x: float = 1e-14,
    atol_v: float = 1e-11,
    max_step: float = 2e-4,
    zeno_v: float = 1e-6,
    max_events: int = 100_000,
) -> RefResult:
    """Simulate from ``(x_init, v_init)`` at ``t = 0`` to ``t_end`` under ``law``.

    ``law`` is an :class:`emva.KeyOnLaw` (``paper`` or ``none``); the
    defaults of the integrator are tight so that the result can serve as the
    truth for the compiled simulator.
    """
    model = Model.from_params(params)
    ctrl = Controller.from_law(law)
    x = model.x0 if x_init is None else float(x_init)
    v = float(v_init)
    t = 0.0
    events: list[RefEvent] = []
    n_segments = 0
    n_fev = 0

    def log(kind: str, vel: float | None = None) -> None:
        events.append(RefEvent(t, kind, x, v if vel is None else vel))

    # initial discrete state (a start on a stop counts as resting on it)
    on_stop = 0
    if x <= model.x_min:
        x, v, on_stop = model.x_min, (-model.r * v if v < 0.0 else v), -1
    elif x >= model.x_max:
        x, v, on_stop = model.x_max, (-model.r * v if v > 0.0 else v), +1
    if v != 0.0:
        on_stop = 0
    log("start")
    s = (1 if v > 0.0 else -1) if v != 0.0 else filippov_direction(model, ctrl, t, x, on_stop)
    if s != 0:
        on_stop = 0
    else:
        log("rest_on_stop" if on_stop else "stick")
    req = ctrl.request(t, s)
    sat = is_saturated(model, ctrl, req, x)
    boundaries = sorted({tb for tb in ctrl.time_events() if 0.0 < tb < t_end} | {t_end})
    status = "completed"

    def at_time_boundary() -> None:
        nonlocal req, sat
        if ctrl.kick_pulses and t == ctrl.kick_end:
            log("kickoff_end")
        req = ctrl.request(t, s)
        sat = is_saturated(model, ctrl, req, x)

    while True:
        if len(events) >= max_events:
            status = "max_events"
            break
        t_next = next(tb for tb in boundaries if tb > t) if t < t_end else t_end
        if t >= t_end:
            break

        if s == 0:  # at rest until the next time event
            t = t_next
            if t >= t_end:
                break
            at_time_boundary()
            s_new = filippov_direction(model, ctrl, t, x, on_stop)
            if s_new != 0:
                log("leave_stop" if on_stop else "slip")
                s, on_stop = s_new, 0
                req = ctrl.request(t, s)
                sat = is_saturated(model, ctrl, req, x)
            continue

        # ---- one smooth segment with the discrete state frozen ---------------
        seg_s = s
        rhs, ev_funcs, kinds = segment(model, ctrl, s, req, sat)
        sol = solve_ivp(rhs, (t, t_next), [x, v], method=method, rtol=rtol,
                        atol=[atol_x, atol_v], events=ev_funcs, max_step=max_step)
        n_segments += 1
        n_fev += sol.nfev
        if sol.status < 0:
            status = "failed"
            break
        if sol.status == 0:  # reached the time boundary
            t, x, v = t_next, float(sol.y[0, -1]), float(sol.y[1, -1])
            at_time_boundary()
            continue

        which = next(j for j, te in enumerate(sol.t_events) if te.size)
        t_seg = t
        t = float(sol.t_events[which][0])
        x, v = (float(c) for c in sol.y_events[which][0])
        kind = kinds[which]
        stop_x = model.x_max if seg_s > 0 else model.x_min
        if kind == "turn" and seg_s * (x - stop_x) > 0.0:
            # The armature went past the stop and turned within one step, so the
            # impact function changed sign twice there and was not seen. x is
            # monotonic on the segment: the first crossing is the only one.
            dense = solve_ivp(rhs, (t_seg, t), sol.y[:, 0], method=method, rtol=rtol,
                              atol=[atol_x, atol_v], max_step=max_step, dense_output=True)
            t = brentq(crossing, t_seg, t, args=(dense.sol, stop_x),
                       xtol=1e-15, rtol=4 * np.finfo(float).eps)
            x, v = (float(c) for c in dense.sol(t))
            kind = "impact"
            n_fev += dense.nfev

        if kind == "turn":
            v = 0.0
            s = filippov_direction(model, ctrl, t, x, 0)
            log("turn" if s != 0 else "stick")
        elif kind == "impact":
            stop = s
            x = model.x_max if stop > 0 else model.x_min
            v_in = v
            v = -model.r * v
            log("impact", v_in)
            away = filippov_direction(model, ctrl, t, x, stop)
            if abs(v) < zeno_v and away == 0:
                if model.r < 1.0 and v != 0.0:  # sum the remaining flights
                    req_in = ctrl.request(t, stop)
                    u_in = applied_force(model, req_in, x, is_saturated(model, ctrl, req_in, x))
                    acc_in = abs(-model.k * (x - model.x0) + u_in) / model.m
                    if acc_in > 0.0:
                        t += 2.0 * abs(v) / (acc_in * (1.0 - model.r))
                v, s, on_stop = 0.0, 0, stop
                log("rest_on_stop")
            elif v == 0.0:
                s = away
                if s == 0:
                    on_stop = stop
                    log("rest_on_stop")
            else:
                s = -stop
        else:  # saturation bound crossed
            sat = not sat
            log("saturate" if sat else "unsaturate")
            continue
        req = ctrl.request(t, s)
        sat = is_saturated(model, ctrl, req, x)

    if status == "completed" and s == 0:
        status = "held" if on_stop else "rest"
    return RefResult(events=events, status=status, final={"t": t, "x": x, "v": v},
                     stats={"segments": n_segments, "rhs_evaluations": n_fev,
                            "events": len(events)})
