"""Compiled event-driven simulator of the EMVA closed loop (private).

The contract, in numbered rules (the public wrapper is :mod:`emva.simulate`):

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
   towards the sign of ``F+ + F-`` and stays if that is exactly zero.
5. An impact maps ``v -> -r v`` at the stop. When the rebound speed falls
   below ``zeno_v`` and the net force holds the armature against the stop, the
   remaining accumulation of impacts is summed in closed form (geometric
   series under constant acceleration) and the armature rests on the stop; it
   leaves when the force pulling away exceeds ``Fs``.
6. At rest nothing changes until the next time event; with none left the run
   ends with status REST (or HELD on a stop).
7. The run ends with a status instead of hanging: ``max_steps``,
   ``max_events``, step-size underflow.
8. The catch force: ``C[C_CATCH] = CATCH_FEEDFORWARD`` reads the gap curve
   ``catch`` of the catching coil's fixed current; ``CATCH_SOFT`` reads
   ``catch`` as the parameters of the soft-landing law
   (:func:`emva._landing_law.track_force`, continuous in ``(x, v)``),
   saturated to the coil bounds (:func:`catch_force`).
"""

import math

import numba as nb
import numpy as np

from ._curve import curve_eval
from ._landing_law import track_force

# -- array layouts shared with emva.simulate ---------------------------------
P_M, P_K, P_X0, P_XMIN, P_XMAX, P_FC, P_FS, P_VS, P_DELTA, P_B, P_R, P_XM = range(12)
P_SIZE = 12

(C_LAW, C_K, C_EPS, C_ESTAR, C_KICK_T, C_KICK_F, C_KICK_DIR, C_KICK_N, C_SATURATE,
 C_CATCH, C_CATCH_DIR) = range(11)
C_SIZE = 11
LAW_NONE, LAW_PAPER, LAW_ENERGY = 0, 1, 2
CATCH_FEEDFORWARD, CATCH_SOFT = 1.0, 2.0  # values of C[C_CATCH] (0: no catch)

T_ON, T_XC, T_RX, T_RV, T_TERMINAL = range(5)
T_SIZE = 5

(O_RTOL, O_ATOL_X, O_ATOL_V, O_HMAX, O_H0, O_MAX_STEPS, O_MAX_EVENTS, O_EVENT_TOL,
 O_ZENO_V, O_STOP_WHEN_HELD) = range(10)
O_SIZE = 10
# the SimulationOptions field behind each slot, in order
OPTION_FIELDS = ("rtol", "atol_x", "atol_v", "h_max", "h0", "max_steps", "max_events",
                 "event_tol", "zeno_v", "stop_when_held")
assert len(OPTION_FIELDS) == O_SIZE

# info array written by the kernel
(I_NEVENTS, I_NSTEPS, I_NREJECT, I_NRHS, I_T, I_X, I_V, I_TK, I_XK, I_VK,
 I_NOUT) = range(11)
I_SIZE = 11

# statuses
ST_RUNNING, ST_COMPLETED, ST_REST, ST_HELD, ST_TARGET, ST_MAX_STEPS, ST_MAX_EVENTS, \
    ST_UNDERFLOW = range(8)
STATUS_NAMES = ("running", "completed", "rest", "held", "target", "max_steps",
                "max_events", "step_size_underflow")

# event kinds
(EV_TURN, EV_STICK, EV_SLIP, EV_IMPACT, EV_REST_ON_STOP, EV_LEAVE_STOP, EV_SAT_ON,
 EV_SAT_OFF, EV_DZ_IN, EV_DZ_OUT, EV_ENERGY, EV_TARGET, EV_KICK_END, EV_START,
 EV_SLIDE_END) = range(15)
EVENT_NAMES = ("turn", "stick", "slip", "impact", "rest_on_stop", "leave_stop",
               "saturate", "unsaturate", "deadzone_in", "deadzone_out", "energy_switch",
               "target_entry", "kickoff_end", "start", "energy_slide_end")

PH_KICK, PH_KEYON, PH_CATCH = 0, 1, 2

# Dormand-Prince 5(4) tableau and dense output (Hairer; as in scipy RK45)
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = (-71 / 57600, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525,
                          1 / 40)
DP = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


# -- model pieces --------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def friction_moving(P, s, v):
    """Stribeck friction for direction s (smoothly extended past v = 0)."""
    w = s * v
    if P[P_DELTA] == 1.0:
        arg = -w / P[P_VS]
    else:
        q = abs(w / P[P_VS]) ** P[P_DELTA]
        arg = -q if w >= 0.0 else q
    if arg > 50.0:
        arg = 50.0
    # far from v = 0 the Stribeck term is below 1e-17 of (Fs - Fc): skip exp
    e = math.exp(arg) if arg > -40.0 else 0.0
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


# -- the integrator ----------------------------------------------------------
@nb.njit(cache=True)
def _dense(x0, v0, h, qx, qv, theta):
    """State at theta in [0, 1] of the last step from its dense coefficients."""
    t2 = theta * theta
    t3 = t2 * theta
    t4 = t3 * theta
    x = x0 + h * (qx[0] * theta + qx[1] * t2 + qx[2] * t3 + qx[3] * t4)
    v = v0 + h * (qv[0] * theta + qv[1] * t2 + qv[2] * t3 + qv[3] * t4)
    return x, v


@nb.njit(cache=True)
def _event_value(kind, P, C, T, bound, x, v, s, ur):
    if kind == EV_TURN:
        return s * v
    if kind == EV_IMPACT:
        return P[P_XMAX] - x if s > 0 else x - P[P_XMIN]
    if kind == EV_SAT_ON:  # saturation surface |u_req| = bound(x)
        d = 1 if ur > 0.0 else -1
        return abs(ur) - bound_towards(P, bound, x, d)
    if kind == EV_DZ_IN:
        return s * v - C[C_EPS]
    if kind == EV_ENERGY:
        return energy(P, x, v) - C[C_ESTAR]
    if kind == EV_TARGET:
        a = (x - T[T_XC]) / T[T_RX]
        b = v / T[T_RV]
        return a * a + b * b - 1.0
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
    """Stages 2-6 of a Dormand-Prince step of size h and its 5th-order result."""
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
def simulate_kernel(P, C, T, O, bound, catch, x_init, v_init, t0, t_end, t_out,
                    out_x, out_v, out_u, ev_t, ev_kind, ev_x, ev_v, info):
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
    ev_t[0] = t
    ev_kind[0] = EV_START
    ev_x[0] = x
    ev_v[0] = v
    n_ev = 1
    if s == 0:
        if n_ev < max_events:
            ev_t[n_ev] = t
            ev_kind[n_ev] = EV_REST_ON_STOP if on_stop != 0 else EV_STICK
            ev_x[n_ev] = x
            ev_v[n_ev] = 0.0
            n_ev += 1

    if target_on:
        a0 = (x - T[T_XC]) / T[T_RX]
        b0 = v / T[T_RV]
        if a0 * a0 + b0 * b0 <= 1.0:
            entered = True
            info[I_TK] = t
            info[I_XK] = x
            info[I_VK] = v

    h = O[O_H0]
    have_k1 = False
    kx1 = 0.0
    kv1 = 0.0
    qx = np.zeros(4)
    qv = np.zeros(4)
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

        if s == 0:
            # at rest: nothing changes before the next time event
            have_k1 = False
            while i_out < n_out and t_out[i_out] <= t_next:
                out_x[i_out] = x
                out_v[i_out] = 0.0
                if phase == PH_CATCH:
                    out_u[i_out] = u_applied(P, C, bound, catch, phase, t_out[i_out], x, 0.0,
                                             1, 0, -1, 0)
                elif phase == PH_KICK:
                    ur0 = u_request(C, phase, t_out[i_out], 0, 0, -1)
                    out_u[i_out] = u_applied(P, C, bound, catch, phase, t_out[i_out], x, 0.0,
                                             0, 0, -1, saturated(P, C, bound, ur0, x))
                else:
                    out_u[i_out] = 0.0
                i_out += 1
            t = t_next
            if t >= t_end:
                status = ST_HELD if on_stop != 0 else ST_REST
                break
            if phase == PH_KICK and t >= kick_end:
                phase = PH_KEYON
                if n_ev < max_events:
                    ev_t[n_ev] = t
                    ev_kind[n_ev] = EV_KICK_END
                    ev_x[n_ev] = x
                    ev_v[n_ev] = 0.0
                    n_ev += 1
            s_new = decide_at_rest(P, C, bound, catch, phase, t, x, on_stop)
            if s_new != 0:
                if n_ev < max_events:
                    ev_t[n_ev] = t
                    ev_kind[n_ev] = EV_LEAVE_STOP if on_stop != 0 else EV_SLIP
                    ev_x[n_ev] = x
                    ev_v[n_ev] = 0.0
                    n_ev += 1
                s = s_new
                on_stop = 0
                dz = 1 if C[C_EPS] > 0.0 else 0
                eside = energy_side(C, P, x, 0.0)
                ur = u_request(C, phase, t, s, dz, eside)
                sat = saturated(P, C, bound, ur, x) if phase != PH_CATCH else 0
            continue

        # ---- one Dormand-Prince step on the frozen discrete state ----------
        if h > h_max:
            h = h_max
        last = False
        if t + h >= t_next:
            h = t_next - t
            last = True
        if h < 1e-15 * max(1.0, abs(t)) and not last:
            status = ST_UNDERFLOW
            break
        if n_steps + n_rej >= max_steps:
            status = ST_MAX_STEPS
            break

        generic = phase == PH_CATCH or (law == LAW_ENERGY and eside == 0)
        if not have_k1:  # first stage, unless reused (FSAL, or after a rejection)
            u1 = (u_applied(P, C, bound, catch, phase, t, x, v, s, dz, eside, sat)
                  if generic else segment_u(P, bound, x, ur, sat))
            kx1 = v
            kv1 = accel(P, x, v, s, u1)
            n_rhs += 1
            have_k1 = True
        kx3, kx4, kx5, kx6, kv3, kv4, kv5, kv6, x_new, v_new = _stages(
            P, C, bound, catch, phase, t, x, v, s, dz, eside, sat, ur, generic, kx1, kv1, h)
        u7 = (u_applied(P, C, bound, catch, phase, t, x_new, v_new, s, dz, eside, sat)
              if generic else segment_u(P, bound, x_new, ur, sat))
        kx7 = v_new
        kv7 = accel(P, x_new, v_new, s, u7)
        n_rhs += 6
        ex = h * (E1 * kx1 + E3 * kx3 + E4 * kx4 + E5 * kx5 + E6 * kx6 + E7 * kx7)
        evv = h * (E1 * kv1 + E3 * kv3 + E4 * kv4 + E5 * kv5 + E6 * kv6 + E7 * kv7)
        scx = atol_x + rtol * max(abs(x), abs(x_new))
        scv = atol_v + rtol * max(abs(v), abs(v_new))
        err = math.sqrt(0.5 * ((ex / scx) ** 2 + (evv / scv) ** 2))
        if not (err <= 1.0):
            n_rej += 1
            if err != err:
                h *= 0.1
            else:
                h *= max(0.2, 0.9 * err ** -0.2)
            continue
        n_steps += 1
        fac = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** -0.2)
        h_next = h * fac

        # ---- events on [t, t + h] ----------------------------------------------
        active[:] = False
        active[0] = True
        active[1] = True
        if phase != PH_CATCH and C[C_SATURATE] != 0.0 and ur != 0.0 and not (
                law == LAW_ENERGY and eside == 0):
            active[2] = True
        if phase == PH_KEYON and C[C_EPS] > 0.0 and law != LAW_NONE:
            active[3] = True
        if phase == PH_KEYON and law == LAW_ENERGY and eside != 0:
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
        maybe = s * v_new <= 0.0 or (x_max - x_new <= 0.0 if s > 0 else x_new - x_min <= 0.0)
        if not maybe and active[2]:
            d = 1 if ur > 0.0 else -1
            gsat = abs(ur) - bound_towards(P, bound, x_new, d)
            maybe = (gsat <= 0.0) if sat == 1 else (gsat >= 0.0)
        if not maybe and active[5]:
            ax_ = (x_new - T[T_XC]) / T[T_RX]
            av_ = v_new / T[T_RV]
            maybe = ax_ * ax_ + av_ * av_ <= 1.0 or abs(0.5 * (x + x_new) - T[T_XC]) < (
                T[T_RX] + 0.5 * h * (abs(v) + abs(v_new)))
        if not maybe:
            maybe = active[3] or active[4] or active[6]
        if maybe or (i_out < n_out and t_out[i_out] <= t + h):
            # dense output coefficients, only when an event or a sample needs them
            for j in range(4):
                qx[j] = (kx1 * DP[0, j] + kx3 * DP[2, j] + kx4 * DP[3, j]
                         + kx5 * DP[4, j] + kx6 * DP[5, j] + kx7 * DP[6, j])
                qv[j] = (kv1 * DP[0, j] + kv3 * DP[2, j] + kv4 * DP[3, j]
                         + kv5 * DP[4, j] + kv6 * DP[5, j] + kv7 * DP[6, j])
        for e in range(kinds.size if maybe else 0):
            if not active[e]:
                continue
            kind = kinds[e]
            gb = _event_value(kind, P, C, T, bound, x_new, v_new, s, ur)
            # side of the surface the segment is on
            if kind == EV_TURN or kind == EV_IMPACT or kind == EV_TARGET or kind == EV_SLIDE_END:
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
            elif kind == EV_IMPACT and theta_turn > 0.0:
                # past the stop and back within the step: the turning point
                # beyond the stop brackets the impact
                xq, vq = _dense(x, v, h, qx, qv, theta_turn)
                if _event_value(kind, P, C, T, bound, xq, vq, s, ur) <= 0.0:
                    hi = theta_turn
            elif kind == EV_TARGET and abs(0.5 * (x + x_new) - T[T_XC]) < (
                    T[T_RX] + 0.5 * h * (abs(v) + abs(v_new))):
                # grazing entries inside one step
                for q in range(1, 4):
                    xq, vq = _dense(x, v, h, qx, qv, 0.25 * q)
                    if _event_value(kind, P, C, T, bound, xq, vq, s, ur) <= 0.0:
                        hi = 0.25 * q
                        break
            if hi < 0.0:
                continue
            glo = side * _event_value(kind, P, C, T, bound, x, v, s, ur)
            if glo <= 0.0:
                # already on the surface at the step start (numerical residue)
                if kind == EV_TURN or kind == EV_IMPACT:
                    xq, vq = _dense(x, v, h, qx, qv, 1e-3)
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
            xh, vh = _dense(x, v, h, qx, qv, hi)
            ghi = side * _event_value(kind, P, C, T, bound, xh, vh, s, ur)
            a_th = lo
            b_th = hi
            fa = glo
            fb = ghi
            keep = 0
            for _it in range(200):
                if (b_th - a_th) * h <= etol:
                    break
                c_th = b_th - fb * (b_th - a_th) / (fb - fa) if fb != fa else 0.5 * (a_th + b_th)
                if not (a_th < c_th < b_th):
                    c_th = 0.5 * (a_th + b_th)
                xc_, vc_ = _dense(x, v, h, qx, qv, c_th)
                fc = side * _event_value(kind, P, C, T, bound, xc_, vc_, s, ur)
                if fc > 0.0:
                    a_th = c_th
                    fa = fc
                    if keep == -1:
                        fb *= 0.5
                    keep = -1
                else:
                    b_th = c_th
                    fb = fc
                    if keep == 1:
                        fa *= 0.5
                    keep = 1
            if kind == EV_TURN:
                theta_turn = b_th
            if b_th < best_theta:
                best_theta = b_th
                best = e

        if best < 0:
            # no event: fill outputs, accept the step
            t_new = t_next if last else t + h
            while i_out < n_out and t_out[i_out] <= t_new:
                th = (t_out[i_out] - t) / h
                xo, vo = _dense(x, v, h, qx, qv, th)
                out_x[i_out] = xo
                out_v[i_out] = vo
                out_u[i_out] = u_applied(P, C, bound, catch, phase, t_out[i_out], xo, vo, s,
                                         dz, eside, sat)
                i_out += 1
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
                    if n_ev < max_events:
                        ev_t[n_ev] = t
                        ev_kind[n_ev] = EV_KICK_END
                        ev_x[n_ev] = x
                        ev_v[n_ev] = v
                        n_ev += 1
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
                if kinds[best] != EV_IMPACT or v_ev == 0.0:
                    break
                dt_fix = -((x_ev - x_max) if s > 0 else (x_ev - x_min)) / v_ev
                if abs(dt_fix) <= 1e-16 or not (0.0 < h_ev + dt_fix < 1.5 * h):
                    break
                h_ev += dt_fix
        else:
            x_ev = x
            v_ev = v
        t_ev = t + h_ev
        while i_out < n_out and t_out[i_out] <= t_ev:
            th = (t_out[i_out] - t) / h
            xo, vo = _dense(x, v, h, qx, qv, th)
            out_x[i_out] = xo
            out_v[i_out] = vo
            out_u[i_out] = u_applied(P, C, bound, catch, phase, t_out[i_out], xo, vo, s, dz,
                                     eside, sat)
            i_out += 1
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
            if s_new == 0:
                log_kind = EV_STICK
            s = s_new
            refresh = True
        elif kind == EV_IMPACT:
            x = x_max if s > 0 else x_min
            stop = s
            v_in = v
            v = -P[P_R] * v
            if n_ev < max_events:
                ev_t[n_ev] = t
                ev_kind[n_ev] = EV_IMPACT
                ev_x[n_ev] = x
                ev_v[n_ev] = v_in
                n_ev += 1
            log_kind = -1
            away = decide_at_rest(P, C, bound, catch, phase, t, x, stop)
            if abs(v) < zeno_v and away == 0:
                # chattering: sum the remaining impacts, then rest on the stop
                if P[P_R] < 1.0 and v != 0.0:
                    if phase == PH_CATCH:
                        f = -P[P_K] * (x - P[P_X0]) + catch_force(P, C, bound, catch, x, 0.0, 0)
                    else:
                        f = rest_force(P, C, bound, phase, t, x, stop)
                    a_in = abs(f) / P[P_M]
                    if a_in > 0.0:
                        t += 2.0 * abs(v) / (a_in * (1.0 - P[P_R]))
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
        elif kind == EV_DZ_IN:
            dz = 0 if dz == 1 else 1
            log_kind = EV_DZ_IN if dz == 1 else EV_DZ_OUT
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

        if log_kind >= 0 and n_ev < max_events:
            ev_t[n_ev] = t
            ev_kind[n_ev] = log_kind
            ev_x[n_ev] = x
            ev_v[n_ev] = v
            n_ev += 1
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
    while i_out < n_out and t_out[i_out] <= t + 1e-15:
        out_x[i_out] = x
        out_v[i_out] = v
        out_u[i_out] = 0.0
        i_out += 1
    info[I_NEVENTS] = n_ev
    info[I_NSTEPS] = n_steps
    info[I_NREJECT] = n_rej
    info[I_NRHS] = n_rhs
    info[I_T] = t
    info[I_X] = x
    info[I_V] = v
    info[I_NOUT] = i_out
    return status
