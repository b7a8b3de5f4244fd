"""Compiled event-driven simulator of the EMVA closed loop (private).

The ideal plant on the simulator core (:mod:`emva._core`, whose rules hold:
tableau, step control, event location, the redone step with the landing on
a stop, the accumulation sum, the buffers). The contract, in numbered rules
(the public wrapper is :mod:`emva.simulate`):

1. State ``(x, v)``; between events the vector field is smooth because every
   switching quantity is frozen in a discrete state: direction of motion
   ``s`` (+1, -1, or 0 at rest), dead-zone flag, energy side, saturation
   flag, phase (kick-off, key-on, catch).
2. Smooth segments are integrated by Dormand-Prince 5(4) with its 4th-order
   dense output; a step never crosses a time event (kick-off boundaries,
   ``t_end``), it ends on it.
3. After each accepted step every active event function is checked at the
   step end (the common ones by a cheap screen first); the target ellipse is
   also checked at three interior points, and an impact whose stop is passed
   and re-crossed inside the step is bracketed by the turning point beyond
   the stop. The earliest root is located on the dense output by the Illinois
   method to ``event_tol`` seconds, and the step is then *redone* to that
   instant so the event state has the full 5th-order accuracy (for an
   impact, Newton steps on the redone step land it on the stop). Other double
   sign changes inside one step are missed (a known blind spot; ``h_max``
   bounds it).
4. At ``v = 0`` the Filippov conditions decide: motion to ``+`` is possible
   when ``F+ > Fs`` and to ``-`` when ``F- < -Fs``, with ``F+-`` the spring,
   control and saturation evaluated on each side of ``v = 0``; otherwise the
   armature sticks. When both are possible (an unstable equilibrium) it moves
   towards the sign of ``F+ + F-`` and stays if that is exactly zero. A
   direction the segment's field reverses at the instant it was decided is a
   stick (no turning point twice at one instant).
5. An impact maps ``v -> -r v`` at the stop. When the Filippov rule on the
   stop holds the armature (rule 4 with the control on its branch away from
   the stop) and either the rebound speed falls below ``zeno_v`` or three
   successive impacts show one geometric series, the remaining accumulation
   of impacts is summed in closed form (core rule 6) and the armature rests
   on the stop; it leaves when the force pulling away exceeds ``Fs``.
6. At rest nothing changes until the next time event; with none left the run
   ends with status REST (or HELD on a stop).
7. The run ends with a status instead of hanging: ``max_steps``,
   ``max_events``, step-size underflow.
8. The catch force: ``C[C_CATCH] = CATCH_FEEDFORWARD`` reads the gap curve
   ``catch`` of the catching coil's fixed current; ``CATCH_SOFT`` reads
   ``catch`` as the parameters of the soft-landing law
   (:func:`emva._landing_law.track_force`, continuous in ``(x, v)``),
   saturated to the coil bounds (:func:`catch_force`).
9. Dead zone ``|v| <= eps`` (no control inside). When both sides of the
   boundary ``v = s eps`` push the speed back onto it (inside, the spring
   beats friction outwards; outside, the law's force, on its side ``E`` vs
   ``E*`` and within the coil bound, pulls it back: only a braking law does),
   the armature slides on it (Filippov): ``v = s eps`` under the equivalent
   control ``u = k (x - x0) + Ff(s eps)``, logged as ``deadzone_slide``. The
   slide ends where one side stops pushing (:func:`dz_slide_value`): into the
   dead zone (``deadzone_in``) or out of it (``deadzone_out``, followed by the
   law's ``energy_switch`` when ``E`` reached ``E*``).
"""

import math

import numba as nb
import numpy as np

from ._core import (
    A21,
    A31,
    A32,
    A41,
    A42,
    A43,
    A51,
    A52,
    A53,
    A54,
    A61,
    A62,
    A63,
    A64,
    A65,
    B1,
    B3,
    B4,
    B5,
    B6,
    accumulation_from_log,
    clamp_step,
    dense_eval,
    dp_dense_coef,
    dp_err_norm,
    dp_err_sq,
    earliest,
    fill_samples,
    illinois_guess,
    illinois_update,
    impact_bracket,
    landing_dt,
    log_event,
    step_control,
    step_status,
    stop_gap,
    target_level,
    target_near,
    turn_value,
    write_info,
    zeno_time,
)
from ._curve import curve_eval
from ._landing_law import track_force
from ._layout import (
    C_CATCH,
    C_CATCH_DIR,
    C_CORE_SIZE,
    C_EPS,
    C_ESTAR,
    C_K,
    C_KICK_DIR,
    C_KICK_F,
    C_KICK_N,
    C_KICK_T,
    C_LAW,
    C_WAVE_DUTY,
    C_WAVE_F,
    C_WAVE_FREQ,
    C_WAVE_PHASE,
    CATCH_SOFT,
    EV_DZ_IN,
    EV_DZ_OUT,
    EV_DZ_SLIDE,
    EV_ENERGY,
    EV_IMPACT,
    EV_KICK_END,
    EV_LEAVE_STOP,
    EV_REST_ON_STOP,
    EV_SAT_OFF,
    EV_SAT_ON,
    EV_SLIDE_END,
    EV_SLIP,
    EV_START,
    EV_STICK,
    EV_TARGET,
    EV_TURN,
    I_CORE_SIZE,
    I_TK,
    I_VK,
    I_XK,
    LAW_ENERGY,
    LAW_NONE,
    LAW_PAPER,
    LAW_RESONANCE,
    O_ATOL_V,
    O_ATOL_X,
    O_EVENT_TOL,
    O_H0,
    O_HMAX,
    O_MAX_STEPS,
    O_RTOL,
    O_STOP_WHEN_HELD,
    O_ZENO_V,
    OUT_V,
    OUT_X,
    P_B,
    P_DELTA,
    P_FC,
    P_FS,
    P_K,
    P_M,
    P_R,
    P_VS,
    P_X0,
    P_XM,
    P_XMAX,
    P_XMIN,
    PH_CATCH,
    PH_KEYON,
    PH_KICK,
    ST_COMPLETED,
    ST_HELD,
    ST_MAX_EVENTS,
    ST_REST,
    ST_RUNNING,
    ST_TARGET,
    T_ON,
    T_TERMINAL,
)
from ._strategy_laws import square_wave, square_wave_next_switch

# -- slots of this plant beyond the core's (emva._core, rule 1) ----------------------
C_SATURATE = C_CORE_SIZE
C_SIZE = C_CORE_SIZE + 1
I_SIZE = I_CORE_SIZE
OUT_U = 2  # sample columns: x, v, then the applied force
OUT_SIZE = 3
DZ_SLIDE = 2  # dead-zone flag: 0 outside, 1 inside, 2 sliding on |v| = eps (rule 9)
#: bound of the Stribeck term past a turning point, in units of its value at the turn
#: (:func:`friction_moving`): with Fs <= 1e4 N, at most 1e7 N beyond the turn, far below
#: a force that could reverse a motion of 1 g within the step floor
STRIBECK_PAST_TURN = 1e3


# -- model pieces --------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def friction_moving(P, s, v):
    """Stribeck friction for direction s, extended past v = 0 (a step that crosses a
    turning point evaluates it there before the turn is located).

    The Stribeck term ``e = exp(-|w / vs|^delta)`` (``w = s v``) is continued to
    ``w < 0`` by ``exp(|w / vs|^delta)`` (analytic for delta = 1), saturated smoothly:
    ``1 + M tanh((exp(|w / vs|^delta) - 1) / M)`` with ``M`` =
    :data:`STRIBECK_PAST_TURN`, the same to 1e-4 while the term is below 18 times its
    value at the turn, and bounded. (Unbounded, capped only at e^50, it made the steps
    under a force that reverses the motion faster than the step floor, 1e-15 s, fail
    the error test down to a step-size underflow: 1e20 N past the turn against a
    catching coil's 1e11 N.)"""
    w = s * v
    if P[P_DELTA] == 1.0:
        arg = -w / P[P_VS]
    else:
        q = abs(w / P[P_VS]) ** P[P_DELTA]
        arg = -q if w >= 0.0 else q
    if arg <= 0.0:
        # far from v = 0 the Stribeck term is below 1e-17 of (Fs - Fc): skip exp
        e = math.exp(arg) if arg > -40.0 else 0.0
    else:  # past the turn: the continuation, saturated smoothly
        e = 1.0 + STRIBECK_PAST_TURN * math.tanh(math.expm1(arg) / STRIBECK_PAST_TURN)
    return s * (P[P_FC] + (P[P_FS] - P[P_FC]) * e) + P[P_B] * v


@nb.njit(cache=True, inline="always")
def bound_towards(P, bound, x, direction):
    """Largest force the coils can exert towards ``direction`` at ``x``."""
    if direction > 0:
        return curve_eval(bound, P[P_XM] - x)
    return curve_eval(bound, x)


@nb.njit(cache=True, inline="always")
def energy(P, x, v):
    d = x - P[P_X0]
    return 0.5 * P[P_M] * v * v + 0.5 * P[P_K] * d * d


@nb.njit(cache=True)
def u_request(C, phase, t, s, dz, eside):
    """Control force requested before saturation (constant on a segment)."""
    if phase == PH_KICK:
        sign = C[C_KICK_DIR]
        if C[C_KICK_N] == 2.0 and t >= C[C_KICK_T]:
            sign = -sign
        return sign * C[C_KICK_F]
    law = int(C[C_LAW])
    if law == LAW_RESONANCE:  # strategy hook: open loop, whatever the motion
        return square_wave(t, C[C_WAVE_F], C[C_WAVE_FREQ], C[C_WAVE_DUTY], C[C_WAVE_PHASE])
    if law == LAW_NONE or dz == 1 or s == 0:
        return 0.0
    u = C[C_K] * s
    if law == LAW_ENERGY and eside > 0:
        u = -u
    return u


@nb.njit(cache=True)
def catch_force(P, C, bound, catch, x, v, s):
    """Net force of the catch phase (rule 8)."""
    if C[C_CATCH] == CATCH_SOFT:
        u = track_force(catch, x, v, friction_moving(P, s, v) if s != 0 else 0.0)
        if u > 0.0:
            return min(u, bound_towards(P, bound, x, 1))
        return max(u, -bound_towards(P, bound, x, -1))
    d = C[C_CATCH_DIR]
    g = P[P_XM] - x if d > 0 else x
    return d * curve_eval(catch, g)


@nb.njit(cache=True)
def u_applied(P, C, bound, catch, phase, t, x, v, s, dz, eside, sat):
    if phase == PH_CATCH:
        return catch_force(P, C, bound, catch, x, v, s)
    if dz == DZ_SLIDE:
        # sliding on |v| = eps (rule 9): the equivalent control holds the speed
        return P[P_K] * (x - P[P_X0]) + friction_moving(P, s, v)
    if eside == 0 and int(C[C_LAW]) == LAW_ENERGY and phase == PH_KEYON and s != 0:
        # sliding on E = E*: the equivalent control cancels friction, within
        # the gain and the coil bound (leaving the surface is an event)
        u = friction_moving(P, s, v)
        lim = C[C_K]
        if C[C_SATURATE] != 0.0:
            d = 1 if u > 0.0 else -1
            bd = bound_towards(P, bound, x, d)
            if bd < lim:
                lim = bd
        if u > lim:
            return lim
        if u < -lim:
            return -lim
        return u
    u = u_request(C, phase, t, s, dz, eside)
    if sat == 1:
        if u > 0.0:
            return bound_towards(P, bound, x, 1)
        if u < 0.0:
            return -bound_towards(P, bound, x, -1)
    return u


@nb.njit(cache=True)
def saturated(P, C, bound, u, x):
    if C[C_SATURATE] == 0.0 or u == 0.0:
        return 0
    d = 1 if u > 0.0 else -1
    return 1 if abs(u) > bound_towards(P, bound, x, d) else 0


@nb.njit(cache=True, inline="always")
def segment_u(P, bound, x, ur, sat):
    """Applied force on an ordinary segment: the constant request or a bound."""
    if sat == 0:
        return ur
    if ur > 0.0:
        return curve_eval(bound, P[P_XM] - x)
    return -curve_eval(bound, x)


@nb.njit(cache=True, inline="always")
def accel(P, x, v, s, u):
    ff = friction_moving(P, s, v) if s != 0 else 0.0
    return (-P[P_K] * (x - P[P_X0]) - ff + u) / P[P_M]


@nb.njit(cache=True)
def energy_side(C, P, x, v):
    if int(C[C_LAW]) != LAW_ENERGY:
        return -1
    return 1 if energy(P, x, v) > C[C_ESTAR] else -1


@nb.njit(cache=True)
def dz_slide_parts(P, C, bound, x, s, eside):
    """The two Filippov conditions of a slide on the dead-zone boundary ``v = s eps``
    (rule 9): ``(s F_in, -s F_out)``, both positive while the armature slides. ``F_in``
    is the net force inside the dead zone (no control), pushing the speed out;
    ``F_out`` the net force outside, with the law's force on the side ``eside`` and
    the coil bound, pulling it back in."""
    v = s * C[C_EPS]
    f_in = -P[P_K] * (x - P[P_X0]) - friction_moving(P, s, v)
    ur = u_request(C, PH_KEYON, 0.0, s, 0, eside)
    u_out = segment_u(P, bound, x, ur, saturated(P, C, bound, ur, x))
    return s * f_in, -s * (f_in + u_out)


@nb.njit(cache=True)
def dz_slide_value(P, C, bound, x, s):
    """Positive while the slide on ``v = s eps`` lasts (rule 9); the law's side is that
    of the energy at the point, so the slide also ends where ``E`` reaches ``E*``."""
    gi, go = dz_slide_parts(P, C, bound, x, s, energy_side(C, P, x, s * C[C_EPS]))
    return gi if gi < go else go


@nb.njit(cache=True)
def rest_force(P, C, bound, phase, t, x, side):
    """Spring + applied control at v = 0 on the side ``side`` of v = 0."""
    dz = 1 if C[C_EPS] > 0.0 else 0
    es = energy_side(C, P, x, 0.0)
    ur = u_request(C, phase, t, side, dz, es)
    if phase == PH_CATCH:
        u = u_applied(P, C, bound, bound, phase, t, x, 0.0, side, dz, es, 0)
    else:
        sat = saturated(P, C, bound, ur, x)
        u = u_applied(P, C, bound, bound, phase, t, x, 0.0, side, dz, es, sat)
    return -P[P_K] * (x - P[P_X0]) + u


@nb.njit(cache=True)
def decide_at_rest(P, C, bound, catch, phase, t, x, on_stop):
    """Filippov decision at v = 0: +1, -1 (slip that way) or 0 (stick)."""
    fs = P[P_FS]
    if phase == PH_CATCH:
        # the catch force at rest does not depend on the direction of motion
        f = -P[P_K] * (x - P[P_X0]) + catch_force(P, C, bound, catch, x, 0.0, 0)
        fp = f
        fn = f
    else:
        fp = rest_force(P, C, bound, phase, t, x, 1)
        fn = rest_force(P, C, bound, phase, t, x, -1)
    pos = fp > fs and on_stop != 1
    neg = fn < -fs and on_stop != -1
    if pos and neg:
        d = fp + fn
        if d > 0.0:
            return 1
        if d < 0.0:
            return -1
        return 0
    if pos:
        return 1
    if neg:
        return -1
    return 0


# -- the integrator (the core's helpers over this plant's (x, v)) ------------------
@nb.njit(cache=True, inline="always")
def _dense(x0, v0, h, q, theta):
    """State at theta in [0, 1] of the last step from its dense coefficients."""
    return dense_eval(x0, h, q, 0, theta), dense_eval(v0, h, q, 1, theta)


@nb.njit(cache=True)
def _event_value(kind, P, C, T, bound, x, v, s, ur):
    if kind == EV_TURN:
        return turn_value(s, v)
    if kind == EV_IMPACT:
        return stop_gap(P, s, x)
    if kind == EV_SAT_ON:  # saturation surface |u_req| = bound(x)
        d = 1 if ur > 0.0 else -1
        return abs(ur) - bound_towards(P, bound, x, d)
    if kind == EV_DZ_IN:
        return s * v - C[C_EPS]
    if kind == EV_DZ_SLIDE:
        return dz_slide_value(P, C, bound, x, s)
    if kind == EV_ENERGY:
        return energy(P, x, v) - C[C_ESTAR]
    if kind == EV_TARGET:
        return target_level(T, x, v)
    if kind == EV_SLIDE_END:  # energy sliding: capacity minus friction to cancel
        lim = C[C_K]
        if C[C_SATURATE] != 0.0:
            bd = bound_towards(P, bound, x, s)
            if bd < lim:
                lim = bd
        return lim - abs(friction_moving(P, s, v))
    return 1.0


@nb.njit(cache=True)
def _stages(P, C, bound, catch, phase, t, x, v, s, dz, eside, sat, ur, generic, kx1, kv1, h):
    """Stages 2-6 of a Dormand-Prince step of size h and its 5th-order result: the core's
    tableau written out for the two components (the hot path: a generic stage helper
    costs this plant 2.5x in run time)."""
    xs = x + h * A21 * kx1
    vs_ = v + h * A21 * kv1
    u = (u_applied(P, C, bound, catch, phase, t, xs, vs_, s, dz, eside, sat)
         if generic else segment_u(P, bound, xs, ur, sat))
    kx2 = vs_
    kv2 = accel(P, xs, vs_, s, u)
    xs = x + h * (A31 * kx1 + A32 * kx2)
    vs_ = v + h * (A31 * kv1 + A32 * kv2)
    u = (u_applied(P, C, bound, catch, phase, t, xs, vs_, s, dz, eside, sat)
         if generic else segment_u(P, bound, xs, ur, sat))
    kx3 = vs_
    kv3 = accel(P, xs, vs_, s, u)
    xs = x + h * (A41 * kx1 + A42 * kx2 + A43 * kx3)
    vs_ = v + h * (A41 * kv1 + A42 * kv2 + A43 * kv3)
    u = (u_applied(P, C, bound, catch, phase, t, xs, vs_, s, dz, eside, sat)
         if generic else segment_u(P, bound, xs, ur, sat))
    kx4 = vs_
    kv4 = accel(P, xs, vs_, s, u)
    xs = x + h * (A51 * kx1 + A52 * kx2 + A53 * kx3 + A54 * kx4)
    vs_ = v + h * (A51 * kv1 + A52 * kv2 + A53 * kv3 + A54 * kv4)
    u = (u_applied(P, C, bound, catch, phase, t, xs, vs_, s, dz, eside, sat)
         if generic else segment_u(P, bound, xs, ur, sat))
    kx5 = vs_
    kv5 = accel(P, xs, vs_, s, u)
    xs = x + h * (A61 * kx1 + A62 * kx2 + A63 * kx3 + A64 * kx4 + A65 * kx5)
    vs_ = v + h * (A61 * kv1 + A62 * kv2 + A63 * kv3 + A64 * kv4 + A65 * kv5)
    u = (u_applied(P, C, bound, catch, phase, t, xs, vs_, s, dz, eside, sat)
         if generic else segment_u(P, bound, xs, ur, sat))
    kx6 = vs_
    kv6 = accel(P, xs, vs_, s, u)
    x_new = x + h * (B1 * kx1 + B3 * kx3 + B4 * kx4 + B5 * kx5 + B6 * kx6)
    v_new = v + h * (B1 * kv1 + B3 * kv3 + B4 * kv4 + B5 * kv5 + B6 * kv6)
    return kx3, kx4, kx5, kx6, kv3, kv4, kv5, kv6, x_new, v_new


@nb.njit(cache=True)
def _fill_u(P, C, bound, catch, phase, t_out, out, i0, i1, s, dz, eside, sat):
    """Applied force of the sample rows [i0, i1) written by fill_samples."""
    for i in range(i0, i1):
        out[i, OUT_U] = u_applied(P, C, bound, catch, phase, t_out[i], out[i, OUT_X],
                                  out[i, OUT_V], s, dz, eside, sat)


@nb.njit(cache=True)
def simulate_kernel(P, C, T, O, bound, catch, x_init, v_init, t0, t_end, t_out, out,
                    ev_t, ev_kind, ev_x, ev_v, info):
    rtol = O[O_RTOL]
    atol_x = O[O_ATOL_X]
    atol_v = O[O_ATOL_V]
    h_max = O[O_HMAX]
    max_steps = int(O[O_MAX_STEPS])
    max_events = ev_t.size
    etol = O[O_EVENT_TOL]
    zeno_v = O[O_ZENO_V]
    stop_when_held = O[O_STOP_WHEN_HELD] != 0.0
    law = int(C[C_LAW])
    x_min = P[P_XMIN]
    x_max = P[P_XMAX]

    t = t0
    x = x_init
    v = v_init
    n_ev = 0
    n_steps = 0
    n_rej = 0
    n_rhs = 0
    i_out = 0
    n_out = t_out.size
    info[I_TK] = np.nan
    info[I_XK] = np.nan
    info[I_VK] = np.nan
    status = ST_RUNNING

    # time events: kick-off boundaries
    kick_t = C[C_KICK_T]
    n_kick = int(C[C_KICK_N])
    phase = PH_KICK if (kick_t > 0.0 and n_kick > 0 and t0 < kick_t * n_kick) else PH_KEYON
    kick_end = kick_t * n_kick

    target_on = T[T_ON] != 0.0
    entered = False

    # initial discrete state
    on_stop = 0
    if x <= x_min:
        x = x_min
        if v < 0.0:
            v = -P[P_R] * v
        on_stop = -1 if v == 0.0 else 0
    elif x >= x_max:
        x = x_max
        if v > 0.0:
            v = -P[P_R] * v
        on_stop = 1 if v == 0.0 else 0
    if v > 0.0:
        s = 1
    elif v < 0.0:
        s = -1
    else:
        s = decide_at_rest(P, C, bound, catch, phase, t, x, on_stop)
    if s != 0:
        on_stop = 0
    dz = 1 if (C[C_EPS] > 0.0 and abs(v) <= C[C_EPS]) else 0
    eside = energy_side(C, P, x, v)
    ur = u_request(C, phase, t, s, dz, eside)
    sat = saturated(P, C, bound, ur, x) if phase != PH_CATCH else 0

    # log the start
    n_ev = log_event(ev_t, ev_kind, ev_x, ev_v, 0, t, EV_START, x, v)
    if s == 0:
        n_ev = log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t,
                         EV_REST_ON_STOP if on_stop != 0 else EV_STICK, x, 0.0)

    if target_on:
        if target_level(T, x, v) <= 0.0:
            entered = True
            info[I_TK] = t
            info[I_XK] = x
            info[I_VK] = v

    h = O[O_H0]
    have_k1 = False
    kx1 = 0.0
    kv1 = 0.0
    q = np.zeros((2, 4))  # dense-output coefficients of x and v
    ybuf = np.zeros(2)
    kinds = np.array([EV_TURN, EV_IMPACT, EV_SAT_ON, EV_DZ_IN, EV_ENERGY, EV_TARGET,
                      EV_SLIDE_END])
    active = np.zeros(kinds.size, dtype=np.bool_)

    while status == ST_RUNNING:
        # next time event
        if phase == PH_KICK:
            t_next = kick_t if t < kick_t else kick_end
            if t_next > t_end:
                t_next = t_end
        else:
            t_next = t_end
            if law == LAW_RESONANCE and phase == PH_KEYON:
                # strategy hook: the switching instants of the wave are time events
                t_sw = square_wave_next_switch(t, C[C_WAVE_FREQ], C[C_WAVE_DUTY],
                                               C[C_WAVE_PHASE])
                if t_sw < t_next:
                    t_next = t_sw

        if s == 0:
            # at rest: nothing changes before the next time event
            have_k1 = False
            ybuf[0] = x
            ybuf[1] = 0.0
            i0 = i_out
            i_out = fill_samples(t_out, out, i_out, t, t_next, 0.0, ybuf, q, 2)
            for i in range(i0, i_out):
                if phase == PH_CATCH:
                    out[i, OUT_U] = u_applied(P, C, bound, catch, phase, t_out[i], x, 0.0,
                                              1, 0, -1, 0)
                elif phase == PH_KICK or law == LAW_RESONANCE:
                    ur0 = u_request(C, phase, t_out[i], 0, 0, -1)
                    out[i, OUT_U] = u_applied(P, C, bound, catch, phase, t_out[i], x, 0.0,
                                              0, 0, -1, saturated(P, C, bound, ur0, x))
                else:
                    out[i, OUT_U] = 0.0
            t = t_next
            if t >= t_end:
                status = ST_HELD if on_stop != 0 else ST_REST
                break
            if phase == PH_KICK and t >= kick_end:
                phase = PH_KEYON
                n_ev = log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_KICK_END, x, 0.0)
            s_new = decide_at_rest(P, C, bound, catch, phase, t, x, on_stop)
            if s_new != 0:
                n_ev = log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t,
                                 EV_LEAVE_STOP if on_stop != 0 else EV_SLIP, x, 0.0)
                s = s_new
                on_stop = 0
                dz = 1 if C[C_EPS] > 0.0 else 0
                eside = energy_side(C, P, x, 0.0)
                ur = u_request(C, phase, t, s, dz, eside)
                sat = saturated(P, C, bound, ur, x) if phase != PH_CATCH else 0
            continue

        # ---- one Dormand-Prince step on the frozen discrete state ----------
        h, last = clamp_step(t, h, h_max, t_next)
        status = step_status(t, h, last, n_steps, n_rej, max_steps)
        if status != ST_RUNNING:
            break

        generic = phase == PH_CATCH or (law == LAW_ENERGY and eside == 0) or dz == DZ_SLIDE
        if not have_k1:  # first stage, unless reused (FSAL, or after a rejection)
            kx1 = v
            u1 = (u_applied(P, C, bound, catch, phase, t, x, v, s, dz, eside, sat)
                  if generic else segment_u(P, bound, x, ur, sat))
            kv1 = accel(P, x, v, s, u1)
            n_rhs += 1
            have_k1 = True
        kx3, kx4, kx5, kx6, kv3, kv4, kv5, kv6, x_new, v_new = _stages(
            P, C, bound, catch, phase, t, x, v, s, dz, eside, sat, ur, generic, kx1, kv1, h)
        kx7 = v_new
        u7 = (u_applied(P, C, bound, catch, phase, t, x_new, v_new, s, dz, eside, sat)
              if generic else segment_u(P, bound, x_new, ur, sat))
        kv7 = accel(P, x_new, v_new, s, u7)
        n_rhs += 6
        err = dp_err_norm(dp_err_sq(h, x, x_new, kx1, kx3, kx4, kx5, kx6, kx7, atol_x, rtol)
                          + dp_err_sq(h, v, v_new, kv1, kv3, kv4, kv5, kv6, kv7, atol_v, rtol),
                          2)
        h_next, accepted, n_steps, n_rej = step_control(h, err, n_steps, n_rej)
        if not accepted:
            h = h_next
            continue

        # ---- events on [t, t + h] ----------------------------------------------
        active[:] = False
        active[0] = True
        active[1] = True
        if phase != PH_CATCH and C[C_SATURATE] != 0.0 and ur != 0.0 and not (
                law == LAW_ENERGY and eside == 0) and dz != DZ_SLIDE:
            active[2] = True
        if phase == PH_KEYON and C[C_EPS] > 0.0 and law != LAW_NONE:
            active[3] = True
        if phase == PH_KEYON and law == LAW_ENERGY and eside != 0 and dz != DZ_SLIDE:
            active[4] = True
        if target_on and not entered:
            active[5] = True
        if phase == PH_KEYON and law == LAW_ENERGY and eside == 0:
            active[6] = True
        best_theta = 2.0
        best = -1
        theta_turn = -1.0  # a turning point inside the step, if any
        # cheap screen of the common events at the step end: most steps have
        # none, and then the general loop below is skipped
        maybe = turn_value(s, v_new) <= 0.0 or stop_gap(P, s, x_new) <= 0.0
        if not maybe and active[2]:
            d = 1 if ur > 0.0 else -1
            gsat = abs(ur) - bound_towards(P, bound, x_new, d)
            maybe = (gsat <= 0.0) if sat == 1 else (gsat >= 0.0)
        if not maybe and active[5]:
            maybe = (target_level(T, x_new, v_new) <= 0.0
                     or target_near(T, x, x_new, v, v_new, h))
        if not maybe:
            maybe = active[3] or active[4] or active[6]
        if maybe or (i_out < n_out and t_out[i_out] <= t + h):
            # dense output coefficients, only when an event or a sample needs them
            for j in range(4):
                q[0, j] = dp_dense_coef(j, kx1, kx3, kx4, kx5, kx6, kx7)
                q[1, j] = dp_dense_coef(j, kv1, kv3, kv4, kv5, kv6, kv7)
        for e in range(kinds.size if maybe else 0):
            if not active[e]:
                continue
            kind = kinds[e]
            if kind == EV_DZ_IN and dz == DZ_SLIDE:
                kind = EV_DZ_SLIDE  # the end of the slide on |v| = eps
            gb = _event_value(kind, P, C, T, bound, x_new, v_new, s, ur)
            # side of the surface the segment is on
            if (kind == EV_TURN or kind == EV_IMPACT or kind == EV_TARGET
                    or kind == EV_SLIDE_END or kind == EV_DZ_SLIDE):
                side = 1.0
            elif kind == EV_SAT_ON:
                side = 1.0 if sat == 1 else -1.0
            elif kind == EV_DZ_IN:
                side = -1.0 if dz == 1 else 1.0
            else:
                side = float(eside)
            lo = 0.0
            hi = -1.0
            if side * gb <= 0.0 and not (kind == EV_TARGET and gb == 0.0):
                hi = 1.0
            elif e >= 2 and best == 1 and kind != EV_TARGET:
                # an impact ends the segment inside the step: the step end lies beyond
                # the stop, where a field such as the coil bound (a pole at zero gap)
                # has no meaning, so the surface is checked at the impact instead
                xq, vq = _dense(x, v, h, q, best_theta)
                if side * _event_value(kind, P, C, T, bound, xq, vq, s, ur) <= 0.0:
                    hi = best_theta
            elif kind == EV_IMPACT and theta_turn > 0.0:
                # past the stop and back within the step (core rule 4)
                hi = impact_bracket(P, s, dense_eval(x, h, q, 0, theta_turn), theta_turn)
            elif kind == EV_TARGET and target_near(T, x, x_new, v, v_new, h):
                # grazing entries inside one step
                for qq in range(1, 4):
                    xq, vq = _dense(x, v, h, q, 0.25 * qq)
                    if _event_value(kind, P, C, T, bound, xq, vq, s, ur) <= 0.0:
                        hi = 0.25 * qq
                        break
            if hi < 0.0:
                continue
            glo = side * _event_value(kind, P, C, T, bound, x, v, s, ur)
            if glo <= 0.0:
                # already on the surface at the step start (numerical residue)
                if kind == EV_TURN or kind == EV_IMPACT:
                    xq, vq = _dense(x, v, h, q, 1e-3)
                    if side * _event_value(kind, P, C, T, bound, xq, vq, s, ur) <= 0.0:
                        theta = 0.0
                        if theta < best_theta:
                            best_theta = theta
                            best = e
                        continue
                    lo = 1e-3
                    glo = side * _event_value(kind, P, C, T, bound, xq, vq, s, ur)
                else:
                    continue
            # Illinois root finding on the dense output
            xh, vh = _dense(x, v, h, q, hi)
            ghi = side * _event_value(kind, P, C, T, bound, xh, vh, s, ur)
            a_th = lo
            b_th = hi
            fa = glo
            fb = ghi
            keep = 0
            it = 0
            while (b_th - a_th) * h > etol and it < 200:
                c_th = illinois_guess(a_th, b_th, fa, fb)
                xc_, vc_ = _dense(x, v, h, q, c_th)
                a_th, b_th, fa, fb, keep = illinois_update(
                    a_th, b_th, fa, fb, keep, c_th,
                    side * _event_value(kind, P, C, T, bound, xc_, vc_, s, ur))
                it += 1
            if kind == EV_TURN:
                theta_turn = b_th
            best_theta, best = earliest(best_theta, best, b_th, e)

        if best < 0:
            # no event: fill outputs, accept the step
            t_new = t_next if last else t + h
            if i_out < n_out and t_out[i_out] <= t_new:
                ybuf[0] = x
                ybuf[1] = v
                i0 = i_out
                i_out = fill_samples(t_out, out, i_out, t, t_new, h, ybuf, q, 2)
                _fill_u(P, C, bound, catch, phase, t_out, out, i0, i_out, s, dz, eside, sat)
            t = t_new
            x = x_new
            v = v_new
            h = h_next
            kx1 = kx7
            kv1 = kv7
            if last:
                have_k1 = False
                if t >= t_end:
                    status = ST_COMPLETED
                    break
                if phase == PH_KICK and t >= kick_end:
                    phase = PH_KEYON
                    n_ev = log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_KICK_END, x, v)
                dz = 1 if (C[C_EPS] > 0.0 and abs(v) <= C[C_EPS]) else 0
                eside = energy_side(C, P, x, v)
                ur = u_request(C, phase, t, s, dz, eside)
                sat = saturated(P, C, bound, ur, x) if phase != PH_CATCH else 0
            continue

        # ---- an event at theta: redo the step to it for full accuracy ------------
        h_ev = best_theta * h
        if h_ev > 0.0:
            # redo the step to the event; for an impact, Newton steps on the
            # redone step land it on the stop (the dense output is one order
            # less accurate, and snapping x alone would change the energy)
            for _newton in range(3):
                (kx3, kx4, kx5, kx6, kv3, kv4, kv5, kv6, x_ev, v_ev) = _stages(
                    P, C, bound, catch, phase, t, x, v, s, dz, eside, sat, ur, generic,
                    kx1, kv1, h_ev)
                n_rhs += 5
                dt_fix = landing_dt(P, s, x_ev, v_ev, h_ev, h) if kinds[best] == EV_IMPACT else 0.0
                if dt_fix == 0.0:
                    break
                h_ev += dt_fix
        else:
            x_ev = x
            v_ev = v
        t_ev = t + h_ev
        if i_out < n_out and t_out[i_out] <= t_ev:
            ybuf[0] = x
            ybuf[1] = v
            i0 = i_out
            i_out = fill_samples(t_out, out, i_out, t, t_ev, h, ybuf, q, 2)
            _fill_u(P, C, bound, catch, phase, t_out, out, i0, i_out, s, dz, eside, sat)
        t = t_ev
        x = x_ev
        v = v_ev
        have_k1 = False
        h = max(h_next, 1e-9) if h_ev > 0.0 else h
        kind = kinds[best]
        log_kind = kind
        refresh = False

        if kind == EV_TURN:
            v = 0.0
            s_new = decide_at_rest(P, C, bound, catch, phase, t, x, 0)
            if h_ev == 0.0 and n_ev > 0 and ev_t[n_ev - 1] == t and ev_kind[n_ev - 1] == EV_TURN:
                # the direction decided at this instant reversed at once (the segment's
                # own field disagrees with the decision at v = 0): a stick, never a
                # second turning point at the same instant
                s_new = 0
            if s_new == 0:
                log_kind = EV_STICK
            s = s_new
            refresh = True
        elif kind == EV_IMPACT:
            x = x_max if s > 0 else x_min
            stop = s
            v_in = v
            v = -P[P_R] * v
            n_ev = log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_IMPACT, x, v_in)
            log_kind = -1
            away = decide_at_rest(P, C, bound, catch, phase, t, x, stop)
            dt_acc = -1.0
            if away == 0 and P[P_R] < 1.0 and v != 0.0 and abs(v) >= zeno_v:
                # an accumulation faster than zeno_v, seen in the impacts (core rule 6)
                dt_acc = accumulation_from_log(ev_t, ev_kind, ev_x, ev_v, n_ev - 1, t, x, v_in)
                if dt_acc > t_next - t:
                    dt_acc = -1.0  # a time event first changes the force: bounce on
            if dt_acc >= 0.0:
                t += dt_acc
                v = 0.0
                s = 0
                on_stop = stop
                log_kind = EV_REST_ON_STOP
            elif abs(v) < zeno_v and away == 0:
                # chattering: sum the remaining impacts, then rest on the stop
                if P[P_R] < 1.0 and v != 0.0:
                    if phase == PH_CATCH:
                        f = -P[P_K] * (x - P[P_X0]) + catch_force(P, C, bound, catch, x, 0.0, 0)
                    else:
                        f = rest_force(P, C, bound, phase, t, x, stop)
                    t += zeno_time(v, abs(f) / P[P_M], P[P_R])
                v = 0.0
                s = 0
                on_stop = stop
                log_kind = EV_REST_ON_STOP
            elif v == 0.0:
                s = away
                if s == 0:
                    on_stop = stop
                    log_kind = EV_REST_ON_STOP
            else:
                s = -stop
            refresh = True
        elif kind == EV_SAT_ON:
            sat = 0 if sat == 1 else 1
            log_kind = EV_SAT_ON if sat == 1 else EV_SAT_OFF
        elif kind == EV_DZ_IN and dz == DZ_SLIDE:
            # the slide on |v| = eps ends (rule 9): into the dead zone when the force
            # inside no longer pushes the speed out, else out of it
            v = s * C[C_EPS]
            gi, go = dz_slide_parts(P, C, bound, x, s, energy_side(C, P, x, v))
            if gi <= go:
                dz = 1
                log_kind = EV_DZ_IN
            else:
                dz = 0
                log_kind = EV_DZ_OUT
                if law == LAW_ENERGY and dz_slide_parts(P, C, bound, x, s, eside)[1] > 0.0:
                    # the braking side would still hold: E reached E* (the energy
                    # switch of the law, as at an EV_ENERGY event)
                    n_ev = log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_DZ_OUT, x, v)
                    log_kind = EV_ENERGY
                    lim = C[C_K]
                    if C[C_SATURATE] != 0.0:
                        bd = bound_towards(P, bound, x, s)
                        if bd < lim:
                            lim = bd
                    eside = 0 if lim > abs(friction_moving(P, s, v)) else -1
            ur = u_request(C, phase, t, s, dz, eside)
            sat = saturated(P, C, bound, ur, x) if (phase != PH_CATCH and eside != 0) else 0
        elif kind == EV_DZ_IN:
            dz = 0 if dz == 1 else 1
            log_kind = EV_DZ_IN if dz == 1 else EV_DZ_OUT
            if phase == PH_KEYON and (law == LAW_PAPER or law == LAW_ENERGY) and eside != 0:
                # both sides of |v| = eps push the speed back onto it: a Filippov slide
                # (rule 9), not a crossing at every step
                gi, go = dz_slide_parts(P, C, bound, x, s, eside)
                if gi > 0.0 and go > 0.0:
                    dz = DZ_SLIDE
                    v = s * C[C_EPS]
                    log_kind = EV_DZ_SLIDE
            ur = u_request(C, phase, t, s, dz, eside)
            sat = saturated(P, C, bound, ur, x) if phase != PH_CATCH else 0
        elif kind == EV_ENERGY:
            # both sides push towards E = E* when the friction can be cancelled
            lim = C[C_K]
            if C[C_SATURATE] != 0.0:
                bd = bound_towards(P, bound, x, s)
                if bd < lim:
                    lim = bd
            if lim > abs(friction_moving(P, s, v)):
                eside = 0
            else:
                eside = -eside
            ur = u_request(C, phase, t, s, dz, eside)
            sat = saturated(P, C, bound, ur, x) if (phase != PH_CATCH and eside != 0) else 0
        elif kind == EV_SLIDE_END:
            # leaves the energy sliding surface: friction is too large to cancel
            eside = -1
            ur = u_request(C, phase, t, s, dz, eside)
            sat = saturated(P, C, bound, ur, x) if phase != PH_CATCH else 0
        elif kind == EV_TARGET:
            entered = True
            info[I_TK] = t
            info[I_XK] = x
            info[I_VK] = v
            if T[T_TERMINAL] != 0.0:
                status = ST_TARGET
            elif C[C_CATCH] != 0.0:
                phase = PH_CATCH
                refresh = True

        if log_kind >= 0:
            n_ev = log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, log_kind, x, v)
        if n_ev >= max_events:
            status = ST_MAX_EVENTS
            break
        if refresh:
            if s == 0:
                v = 0.0
                if on_stop != 0 and phase == PH_CATCH and stop_when_held:
                    status = ST_HELD
                    break
            dz = 1 if (C[C_EPS] > 0.0 and abs(v) <= C[C_EPS]) else 0
            eside = energy_side(C, P, x, v) if not (law == LAW_ENERGY and eside == 0) else 0
            ur = u_request(C, phase, t, s, dz, eside)
            sat = saturated(P, C, bound, ur, x) if phase != PH_CATCH else 0
        if t >= t_end:
            status = ST_COMPLETED if s != 0 else (ST_HELD if on_stop != 0 else ST_REST)

    # fill the remaining samples (a terminal event ended the run early)
    ybuf[0] = x
    ybuf[1] = v
    i0 = i_out
    i_out = fill_samples(t_out, out, i_out, t, t + 1e-15, 0.0, ybuf, q, 2)
    for i in range(i0, i_out):
        out[i, OUT_U] = 0.0
    write_info(info, n_ev, n_steps, n_rej, n_rhs, i_out, t, x, v)
    return status
