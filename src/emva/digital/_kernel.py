"""Compiled event-driven simulator of the sampled (digital) EMVA loop (private).

The contract, in numbered rules (the public wrapper is :mod:`emva.digital.loop`;
the rules of :mod:`emva._kernel` hold unless changed here):

1. Continuous state ``y = (x, v, i_u, i_l)``: position, velocity and the two
   coil currents. Between events the vector field is smooth: the direction
   of motion ``s``, the stop contact, the hysteresis mode of each coil
   (+1 supply, 0 freewheel, -1 reverse supply) and the held current
   references are frozen discrete states.
2. Smooth segments are integrated by Dormand-Prince 5(4) with its dense
   output (tableau of :mod:`emva._kernel`). A step never crosses a sample
   instant ``t0 + k Ts`` nor ``t_end``: the sample instants are time events.
3. The position sensor's first-order lag ``z' = wc (x - z)`` is integrated
   exactly along the dense-output polynomial of ``x`` (particular solution
   of a polynomial input plus the decaying homogeneous term), so a 37 kHz
   sensor adds no stiffness. ``wc = 0`` means an ideal sensor (``z = x``).
4. At a sample instant the controller runs once, in this order: reading
   ``clip(round((z + offset + sigma n_k) / q) q, 0, range) - offset`` with
   the k-th pre-drawn standard normal ``n_k``; the velocity estimator (an IIR
   filter, direct form II transposed); the law (kick-off, ``K dz(v)``, or
   the catch once the estimate is inside the detection ellipse); the
   force-to-current inversion at the measured gap, clipped to ``iref_max``;
   the references are then held (zero-order hold). With the coil actuator
   the hysteresis modes are re-evaluated; with the ideal actuator the
   currents jump to the references.
5. State events, located by Illinois root finding on the dense output to
   ``event_tol`` and the step redone to the event: turning point ``v = 0``,
   impact, slip while at rest (the net force reaches ``Fs``), each coil's
   hysteresis switch, and the first entry of the *true* state into the
   target ellipse. The transition at an event is forced (the mode the event
   stands for), never re-decided from a numerically marginal sign.
6. At ``v = 0`` the applied force does not depend on the direction of motion
   between samples, so the Filippov decision is: slip towards the net force
   when ``|F| > Fs`` (away from a stop only), otherwise stick. While stuck
   the currents keep evolving and the slip event watches the net force. A
   new direction that reverses at once (``|F|`` just at ``Fs`` and falling)
   is a stick; a stick that starts with ``|F|`` at ``Fs`` slips at once only
   if ``|F|`` is still growing, and not twice at the same instant.
7. Impacts ``v -> -r v``. A rebound slower than ``zeno_v`` with the net
   force holding the armature ends in rest on the stop; the remaining
   accumulation time (below ``2 zeno_v / (a (1 - r))``) is neglected.
8. Coil ``k``: ``L(g) di/dt = m_k V - R i - i L'(g) dg/dt`` with
   ``L(g) = L_leak + L_c / (g + L_g0)``; the reverse mode ends at
   ``i = iref`` (at ``i = 0`` for a switched-off coil: the bridge diodes
   block a negative current).
9. The run ends with a status (names of :mod:`emva._kernel`); the whole
   state is written back to ``X`` and ``W`` so a later call continues it.
10. Energy: two quadrature states ride along, ``y[4] = int p_supply dt``
    with ``p_supply = V (m_u i_u + m_l i_l)`` (the reverse mode returns
    energy to the supply) and ``y[5] = int R (i_u^2 + i_l^2) dt`` (copper
    loss); with the ideal actuator both are the copper loss. They are
    integrated by the same stages but left out of the step-size control, so
    the trajectory is the same with or without them.
11. Soft landing (``C[C_CATCH] = CATCH_SOFT``): the catch phase runs the law of
    :mod:`emva._landing_law` once per sample with its parameters ``L``; its
    mode lives in ``X[X_LMODE]``.
"""

import math

import numba as nb
import numpy as np

from .._force import current_for, force_ig
from .._kernel import (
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
    DP,
    E1,
    E3,
    E4,
    E5,
    E6,
    E7,
    EV_IMPACT,
    EV_KICK_END,
    EV_LEAVE_STOP,
    EV_REST_ON_STOP,
    EV_SLIP,
    EV_START,
    EV_STICK,
    EV_TARGET,
    EV_TURN,
    LAW_ENERGY,
    LAW_NONE,
    P_FS,
    P_K,
    P_M,
    P_R,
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
    ST_MAX_STEPS,
    ST_REST,
    ST_RUNNING,
    ST_TARGET,
    ST_UNDERFLOW,
    T_ON,
    T_RV,
    T_RX,
    T_TERMINAL,
    T_XC,
    friction_moving,
)
from .._landing_law import MODE_APPROACH, bench_step

# -- array layouts shared with emva.digital.loop -------------------------------
# coil / actuator
E_R, E_LS, E_LC, E_LG, E_V, E_H, E_H2, E_IREF_MAX, E_ACT = range(9)
E_SIZE = 9
ACT_COIL, ACT_IDEAL = 0, 1

# sensor and sampling
S_TS, S_WC, S_SIGMA, S_Q, S_RANGE, S_OFFSET = range(6)
S_SIZE = 6

# controller
(C_LAW, C_K, C_EPS, C_ESTAR, C_KICK_T, C_KICK_F, C_KICK_DIR, C_KICK_N, C_CATCH, C_CATCH_I,
 C_CATCH_DIR, C_DET_XC, C_DET_RX, C_DET_RV) = range(14)
C_SIZE = 14
CATCH_FEEDFORWARD, CATCH_SOFT = 1.0, 2.0  # values of C[C_CATCH] (0: no catch)

# options
(O_RTOL, O_ATOL_X, O_ATOL_V, O_ATOL_I, O_HMAX, O_H0, O_MAX_STEPS, O_EVENT_TOL, O_ZENO_V,
 O_STOP_WHEN_HELD) = range(10)
O_SIZE = 10
# the DigitalOptions field behind each slot, in order
OPTION_FIELDS = ("rtol", "atol_x", "atol_v", "atol_i", "h_max", "h0", "max_steps", "event_tol",
                 "zeno_v", "stop_when_held")
assert len(OPTION_FIELDS) == O_SIZE

# state carried between calls
(X_T, X_X, X_V, X_IU, X_IL, X_Z, X_S, X_ONSTOP, X_MU, X_ML, X_IREF_U, X_IREF_L, X_PHASE,
 X_K, X_T0, X_KICK_T0, X_ENTERED, X_H, X_UREQ, X_XHAT, X_VHAT, X_ESUP, X_ECU, X_LMODE) = range(24)
X_SIZE = 24

# continuous state: x, v, i_u, i_l, then the energy quadratures (rule 10)
NY = 6

# info written by the kernel
(I_NEVENTS, I_NSTEPS, I_NREJECT, I_NRHS, I_TK, I_XK, I_VK, I_NOUT, I_NREC, I_NSWITCH,
 I_TDET, I_XDET, I_VDET, I_IU_MAX, I_IL_MAX, I_TSEAT, I_VSEAT, I_THELD, I_NSAMPLES,
 I_ESUP_DET, I_ECU_DET, I_ESUP_HELD, I_ECU_HELD, I_I_PEAK, I_P_PEAK) = range(25)
I_SIZE = 25

# event kinds beyond those of emva._kernel
EV_CATCH_START = 15

# sample record columns
R_T, R_XHAT, R_VHAT, R_UREQ, R_IREF_U, R_IREF_L, R_LMODE = range(7)
R_SIZE = 7

# output columns
OUT_X, OUT_V, OUT_U, OUT_IU, OUT_IL, OUT_ESUP, OUT_PSUP = range(7)
OUT_SIZE = 7

# local event slots
_EV_TURN, _EV_IMPACT, _EV_TARGET, _EV_SLIP, _EV_HYST_U, _EV_HYST_L = range(6)
_N_EV = 6

# Runge-Kutta matrix from the tableau constants of the ideal kernel
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [A21, 0.0, 0.0, 0.0, 0.0],
    [A31, A32, 0.0, 0.0, 0.0],
    [A41, A42, A43, 0.0, 0.0],
    [A51, A52, A53, A54, 0.0],
    [A61, A62, A63, A64, A65],
])
_B = np.array([B1, 0.0, B3, B4, B5, B6, 0.0])
_E = np.array([E1, 0.0, E3, E4, E5, E6, E7])


@nb.njit(cache=True, inline="always")
def net_force(P, M, x, iu, il):
    """u = F(i_l, xM - x) - F(i_u, x): positive opens."""
    return force_ig(M, il, P[P_XM] - x) - force_ig(M, iu, x)


# -- coils -----------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def coil_didt(E, mode, i, g, gdot):
    d = g + E[E_LG]
    L = E[E_LS] + E[E_LC] / d
    dLdg = -E[E_LC] / (d * d)
    return (mode * E[E_V] - E[E_R] * i - i * dLdg * gdot) / L


@nb.njit(cache=True)
def hyst_mode(mode, i, iref, h, h2):
    """Mode of a double-band hysteresis controller after a reference change."""
    for _it in range(4):
        e = i - iref
        if iref <= 0.0:
            new = -1 if i > 0.0 else 0
        elif mode == 1:
            new = 0 if e >= h else 1
        elif mode == 0:
            if e <= -h:
                new = 1
            elif e >= h2:
                new = -1
            else:
                new = 0
        else:
            new = 0 if e <= 0.0 else -1
        if new == mode:
            break
        mode = new
    return mode


@nb.njit(cache=True, inline="always")
def hyst_value(mode, i, iref, h, h2):
    """Positive while the mode holds; its zero is the next switch."""
    if mode == 1:
        return iref + h - i
    if mode == 0:
        a = i - (iref - h)
        b = iref + h2 - i
        return a if a < b else b
    return i - iref


@nb.njit(cache=True)
def hyst_next(mode, i, iref, h, h2):
    """Mode after the switch located by hyst_value."""
    if mode == 1 or mode == -1:
        return 0
    return 1 if i - iref < 0.5 * (h2 - h) else -1


# -- plant -----------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def rhs(P, M, E, y, s, mu, ml, out):
    x = y[0]
    v = y[1]
    gl = P[P_XM] - x
    if s != 0:
        u = force_ig(M, y[3], gl) - force_ig(M, y[2], x)
        out[0] = v
        out[1] = (-P[P_K] * (x - P[P_X0]) - friction_moving(P, s, v) + u) / P[P_M]
    else:
        out[0] = 0.0
        out[1] = 0.0
        v = 0.0
    if E[E_ACT] == ACT_COIL:
        out[2] = coil_didt(E, mu, y[2], x, v)
        out[3] = coil_didt(E, ml, y[3], gl, -v)
    else:
        out[2] = 0.0
        out[3] = 0.0
    copper = E[E_R] * (y[2] * y[2] + y[3] * y[3])
    out[4] = supply_power(E, mu, ml, y[2], y[3]) if E[E_ACT] == ACT_COIL else copper
    out[5] = copper


@nb.njit(cache=True, inline="always")
def supply_power(E, mu, ml, iu, il):
    """Power drawn from the supply (negative while a reverse mode returns energy)."""
    return E[E_V] * (mu * iu + ml * il)


@nb.njit(cache=True, inline="always")
def rest_decision(P, f, on_stop):
    """Filippov at v = 0 with a direction-independent force: +1, -1 or 0."""
    fs = P[P_FS]
    if f > fs and on_stop != 1:
        return 1
    if f < -fs and on_stop != -1:
        return -1
    return 0


@nb.njit(cache=True, inline="always")
def slip_value(P, f, on_stop):
    fs = P[P_FS]
    if on_stop == 1:
        return f + fs
    if on_stop == -1:
        return fs - f
    return fs - abs(f)


# -- integrator pieces -------------------------------------------------------------------
@nb.njit(cache=True)
def rk_stages(P, M, E, y, h, s, mu, ml, ks, ytmp, ynew, n_stages):
    """Stages 2..n_stages of Dormand-Prince (ks[0] = f(y) on entry); ynew = 5th order."""
    for st in range(1, n_stages):
        for c in range(NY):
            acc = 0.0
            for j in range(st):
                acc += _A[st, j] * ks[j, c]
            ytmp[c] = y[c] + h * acc
        rhs(P, M, E, ytmp, s, mu, ml, ks[st])
    for c in range(NY):
        acc = 0.0
        for j in range(6):
            acc += _B[j] * ks[j, c]
        ynew[c] = y[c] + h * acc


@nb.njit(cache=True, inline="always")
def dense_at(y, h, q, theta, out):
    t2 = theta * theta
    t3 = t2 * theta
    t4 = t3 * theta
    for c in range(NY):
        out[c] = y[c] + h * (q[0, c] * theta + q[1, c] * t2 + q[2, c] * t3 + q[3, c] * t4)


@nb.njit(cache=True)
def sensor_lag(z0, x0, h, q, span, wc):
    """Sensor state after ``span`` seconds along the step's x polynomial (rule 3)."""
    c1 = q[0, 0]
    c2 = q[1, 0] / h
    c3 = q[2, 0] / (h * h)
    c4 = q[3, 0] / (h * h * h)
    x_end = x0 + span * (c1 + span * (c2 + span * (c3 + span * c4)))
    if wc == 0.0:
        return x_end
    tc = 1.0 / wc
    # coefficients of z_p = sum_k (-tc)^k d^k x / dt^k
    d4 = c4
    d3 = c3 - 4.0 * tc * d4
    d2 = c2 - 3.0 * tc * d3
    d1 = c1 - 2.0 * tc * d2
    d0 = x0 - tc * d1
    zp_end = d0 + span * (d1 + span * (d2 + span * (d3 + span * d4)))
    return zp_end + (z0 - d0) * math.exp(-wc * span)


@nb.njit(cache=True, inline="always")
def event_value(kind, P, M, E, T, y, s, on_stop, mu, ml, iref_u, iref_l):
    if kind == _EV_TURN:
        return s * y[1]
    if kind == _EV_IMPACT:
        return P[P_XMAX] - y[0] if s > 0 else y[0] - P[P_XMIN]
    if kind == _EV_TARGET:
        a = (y[0] - T[T_XC]) / T[T_RX]
        b = y[1] / T[T_RV]
        return a * a + b * b - 1.0
    if kind == _EV_SLIP:
        f = -P[P_K] * (y[0] - P[P_X0]) + net_force(P, M, y[0], y[2], y[3])
        return slip_value(P, f, on_stop)
    if kind == _EV_HYST_U:
        return hyst_value(mu, y[2], iref_u, E[E_H], E[E_H2])
    return hyst_value(ml, y[3], iref_l, E[E_H], E[E_H2])


@nb.njit(cache=True)
def iir_step(B, A, W, xin):
    yout = B[0] * xin + W[0]
    n = W.size
    for j in range(n - 1):
        W[j] = B[j + 1] * xin - A[j + 1] * yout + W[j + 1]
    W[n - 1] = B[n] * xin - A[n] * yout
    return yout


@nb.njit(cache=True)
def measure(P, S, z, noise_k):
    """Sensor reading turned back into a position estimate (rule 4)."""
    r = z + S[S_OFFSET] + S[S_SIGMA] * noise_k
    q = S[S_Q]
    if q > 0.0:
        r = q * math.floor(r / q + 0.5)
    if r < 0.0:
        r = 0.0
    elif r > S[S_RANGE]:
        r = S[S_RANGE]
    return r - S[S_OFFSET]


@nb.njit(cache=True)
def law_force(P, C, xhat, vhat):
    law = int(C[C_LAW])
    if law == LAW_NONE or abs(vhat) <= C[C_EPS]:
        return 0.0
    u = C[C_K] if vhat > 0.0 else -C[C_K]
    if law == LAW_ENERGY:
        d = xhat - P[P_X0]
        if 0.5 * P[P_M] * vhat * vhat + 0.5 * P[P_K] * d * d > C[C_ESTAR]:
            u = -u
    return u


@nb.njit(cache=True)
def _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t, kind, x, v):
    if n_ev < ev_t.size:
        ev_t[n_ev] = t
        ev_kind[n_ev] = kind
        ev_x[n_ev] = x
        ev_v[n_ev] = v
        return n_ev + 1
    return n_ev


@nb.njit(cache=True)
def _fill_outputs(P, M, E, mu, ml, y, h, q, t, t_hi, t_out, out, i_out, tmp, frozen):
    """Samples of the step [t, t + h] up to t_hi from the dense output."""
    n_out = t_out.size
    while i_out < n_out and t_out[i_out] <= t_hi:
        if frozen or h <= 0.0:
            for c in range(NY):
                tmp[c] = y[c]
        else:
            dense_at(y, h, q, (t_out[i_out] - t) / h, tmp)
        out[i_out, OUT_X] = tmp[0]
        out[i_out, OUT_V] = tmp[1]
        out[i_out, OUT_IU] = tmp[2]
        out[i_out, OUT_IL] = tmp[3]
        out[i_out, OUT_U] = net_force(P, M, tmp[0], tmp[2], tmp[3])
        out[i_out, OUT_ESUP] = tmp[4]
        out[i_out, OUT_PSUP] = (supply_power(E, mu, ml, tmp[2], tmp[3]) if E[E_ACT] == ACT_COIL
                                else E[E_R] * (tmp[2] * tmp[2] + tmp[3] * tmp[3]))
        i_out += 1
    return i_out


@nb.njit(cache=True, inline="always")
def _peaks(E, mu, ml, y, i_peak, p_peak):
    """Running peaks of the coil current and of the supply power (rule 10)."""
    if y[2] > i_peak:
        i_peak = y[2]
    if y[3] > i_peak:
        i_peak = y[3]
    pw = (supply_power(E, mu, ml, y[2], y[3]) if E[E_ACT] == ACT_COIL
          else E[E_R] * (y[2] * y[2] + y[3] * y[3]))
    if pw > p_peak:
        p_peak = pw
    return i_peak, p_peak


# -- the kernel ---------------------------------------------------------------------------
@nb.njit(cache=True)
def digital_kernel(P, M, E, S, C, L, T, O, B, A, X, W, noise, t_end, t_out, out, rec,
                   ev_t, ev_kind, ev_x, ev_v, info):
    rtol = O[O_RTOL]
    h_max = O[O_HMAX]
    max_steps = int(O[O_MAX_STEPS])
    etol = O[O_EVENT_TOL]
    zeno_v = O[O_ZENO_V]
    stop_when_held = O[O_STOP_WHEN_HELD] != 0.0
    coil = E[E_ACT] == ACT_COIL
    hb = E[E_H]
    hb2 = E[E_H2]
    ts = S[S_TS]
    wc = S[S_WC]
    x_min = P[P_XMIN]
    x_max = P[P_XMAX]
    atol = np.array([O[O_ATOL_X], O[O_ATOL_V], O[O_ATOL_I], O[O_ATOL_I]])

    y = np.array([X[X_X], X[X_V], X[X_IU], X[X_IL], X[X_ESUP], X[X_ECU]])
    t = X[X_T]
    z = X[X_Z]
    s = int(X[X_S])
    on_stop = int(X[X_ONSTOP])
    mu = int(X[X_MU])
    ml = int(X[X_ML])
    iref_u = X[X_IREF_U]
    iref_l = X[X_IREF_L]
    phase = int(X[X_PHASE])
    k = int(X[X_K])
    k_first = k
    t0 = X[X_T0]
    kick_t0 = X[X_KICK_T0]
    entered = X[X_ENTERED] != 0.0
    h = X[X_H]
    u_req = X[X_UREQ]
    xhat = X[X_XHAT]
    vhat = X[X_VHAT]
    lmode = int(X[X_LMODE])
    kick_end = C[C_KICK_T] * C[C_KICK_N]

    ks = np.zeros((7, NY))
    q = np.zeros((4, NY))
    ytmp = np.zeros(NY)
    ynew = np.zeros(NY)
    yev = np.zeros(NY)
    active = np.zeros(_N_EV, dtype=np.bool_)

    n_ev = 0
    n_steps = 0
    n_rej = 0
    n_rhs = 0
    n_switch = 0
    i_out = 0
    n_rec = 0
    iu_max = info[I_IU_MAX]
    il_max = info[I_IL_MAX]
    i_peak = info[I_I_PEAK]
    p_peak = info[I_P_PEAK]
    status = ST_RUNNING
    t_marginal = -np.inf
    n_ev = _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_START, y[0], y[1])

    while status == ST_RUNNING:
        t_sample = t0 + k * ts
        # ---- the controller runs at a sample instant (rule 4) -------------------------
        if t >= t_sample:
            j = k - k_first
            nk = noise[j] if j < noise.size else 0.0
            xhat = measure(P, S, z, nk)
            vhat = iir_step(B, A, W, xhat)
            k += 1
            if phase == PH_KICK and t - kick_t0 >= kick_end - 1e-15:
                phase = PH_KEYON
                n_ev = _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_KICK_END, y[0], y[1])
            if phase == PH_KEYON and C[C_CATCH] != 0.0:
                a_ = (xhat - C[C_DET_XC]) / C[C_DET_RX]
                b_ = vhat / C[C_DET_RV]
                if a_ * a_ + b_ * b_ <= 1.0:
                    phase = PH_CATCH
                    info[I_TDET] = t
                    info[I_XDET] = xhat
                    info[I_VDET] = vhat
                    info[I_ESUP_DET] = y[4]
                    info[I_ECU_DET] = y[5]
                    lmode = MODE_APPROACH
                    n_ev = _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_CATCH_START, y[0],
                                y[1])
            xg = xhat
            if xg < x_min:
                xg = x_min
            elif xg > x_max:
                xg = x_max
            if phase == PH_CATCH and C[C_CATCH] != CATCH_SOFT:
                u_req = 0.0
                ic = C[C_CATCH_I] if C[C_CATCH_I] < E[E_IREF_MAX] else E[E_IREF_MAX]
                if C[C_CATCH_DIR] > 0.0:
                    iref_l = ic
                    iref_u = 0.0
                else:
                    iref_u = ic
                    iref_l = 0.0
            else:
                if phase == PH_KICK:
                    u_req = C[C_KICK_DIR] * C[C_KICK_F]
                    if t - kick_t0 >= C[C_KICK_T] - 1e-15:
                        u_req = -u_req
                elif phase == PH_CATCH:  # soft landing (rule 11)
                    s_hat = 1 if vhat > 0.0 else (-1 if vhat < 0.0 else 0)
                    lmode, u_req = bench_step(
                        L, M, lmode, xhat, vhat, y[3] if C[C_CATCH_DIR] > 0.0 else y[2],
                        net_force(P, M, xg, y[2], y[3]), law_force(P, C, xhat, vhat),
                        friction_moving(P, s_hat, vhat))
                else:
                    u_req = law_force(P, C, xhat, vhat)
                iref_u = 0.0
                iref_l = 0.0
                if u_req > 0.0:
                    iref_l = min(current_for(M, u_req, P[P_XM] - xg), E[E_IREF_MAX])
                elif u_req < 0.0:
                    iref_u = min(current_for(M, -u_req, xg), E[E_IREF_MAX])
            if n_rec < rec.shape[0]:
                rec[n_rec, R_T] = t
                rec[n_rec, R_XHAT] = xhat
                rec[n_rec, R_VHAT] = vhat
                rec[n_rec, R_UREQ] = u_req
                rec[n_rec, R_IREF_U] = iref_u
                rec[n_rec, R_IREF_L] = iref_l
                rec[n_rec, R_LMODE] = lmode if phase == PH_CATCH else -1
                n_rec += 1
            if coil:
                mu = hyst_mode(mu, y[2], iref_u, hb, hb2)
                ml = hyst_mode(ml, y[3], iref_l, hb, hb2)
            else:
                y[2] = iref_u
                y[3] = iref_l
            if s == 0:
                f = -P[P_K] * (y[0] - P[P_X0]) + net_force(P, M, y[0], y[2], y[3])
                s_new = rest_decision(P, f, on_stop)
                if s_new != 0:
                    n_ev = _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t,
                                EV_LEAVE_STOP if on_stop != 0 else EV_SLIP, y[0], 0.0)
                    s = s_new
                    on_stop = 0
            if phase != PH_CATCH:
                if y[2] > iu_max:
                    iu_max = y[2]
                if y[3] > il_max:
                    il_max = y[3]
            continue

        t_next = t_sample if t_sample < t_end else t_end
        if t >= t_end:
            status = ST_COMPLETED if s != 0 else (ST_HELD if on_stop != 0 else ST_REST)
            break

        # ---- nothing moves before the next time event --------------------------------------
        quiet = s == 0 and (not coil or (y[2] == 0.0 and y[3] == 0.0 and iref_u == 0.0
                                         and iref_l == 0.0))
        if quiet:
            i_out = _fill_outputs(P, M, E, mu, ml, y, 0.0, q, t, t_next, t_out, out, i_out, ytmp,
                                  True)
            if wc > 0.0:
                z = y[0] + (z - y[0]) * math.exp(-wc * (t_next - t))
            else:
                z = y[0]
            t = t_next
            continue

        # ---- one Dormand-Prince step on the frozen discrete state --------------------------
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
        rhs(P, M, E, y, s, mu, ml, ks[0])
        rk_stages(P, M, E, y, h, s, mu, ml, ks, ytmp, ynew, 6)
        rhs(P, M, E, ynew, s, mu, ml, ks[6])
        n_rhs += 7
        err = 0.0
        for c in range(4):
            ec = 0.0
            for j in range(7):
                ec += _E[j] * ks[j, c]
            sc = atol[c] + rtol * max(abs(y[c]), abs(ynew[c]))
            err += (h * ec / sc) ** 2
        err = math.sqrt(0.25 * err)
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
        for jj in range(4):
            for c in range(NY):
                q[jj, c] = (ks[0, c] * DP[0, jj] + ks[2, c] * DP[2, jj] + ks[3, c] * DP[3, jj]
                            + ks[4, c] * DP[4, jj] + ks[5, c] * DP[5, jj]
                            + ks[6, c] * DP[6, jj])

        # ---- events on [t, t + h] ----------------------------------------------------------
        active[:] = False
        if s != 0:
            active[_EV_TURN] = True
            active[_EV_IMPACT] = True
        else:
            active[_EV_SLIP] = True
        if T[T_ON] != 0.0 and not entered:
            active[_EV_TARGET] = True
        if coil:
            active[_EV_HYST_U] = True
            active[_EV_HYST_L] = True
        best_theta = 2.0
        best = -1
        for e in range(_N_EV):
            if not active[e]:
                continue
            ga = event_value(e, P, M, E, T, y, s, on_stop, mu, ml, iref_u, iref_l)
            gb = event_value(e, P, M, E, T, ynew, s, on_stop, mu, ml, iref_u, iref_l)
            lo = 0.0
            glo = ga
            hi = -1.0
            if gb <= 0.0 and not (e == _EV_TARGET and gb == 0.0):
                hi = 1.0
            elif e == _EV_TARGET:
                for qq in range(1, 4):
                    dense_at(y, h, q, 0.25 * qq, ytmp)
                    if event_value(e, P, M, E, T, ytmp, s, on_stop, mu, ml, iref_u,
                                   iref_l) <= 0.0:
                        hi = 0.25 * qq
                        break
            if hi < 0.0:
                continue  # (the root may precede best_theta even when hi exceeds it)
            if glo <= 0.0:
                # on the surface at the step start (the event that started this segment)
                if e == _EV_TARGET:
                    continue
                if e == _EV_SLIP:
                    # marginal stick (|F| at Fs): slip now only if |F| keeps growing
                    if t > t_marginal and gb <= glo and gb <= 0.0:
                        best_theta = 0.0
                        best = e
                    continue
                dense_at(y, h, q, 1e-3, ytmp)
                gq = event_value(e, P, M, E, T, ytmp, s, on_stop, mu, ml, iref_u, iref_l)
                if gq <= 0.0:
                    best_theta = 0.0
                    best = e
                    continue
                lo = 1e-3
                glo = gq
            dense_at(y, h, q, hi, ytmp)
            ghi = event_value(e, P, M, E, T, ytmp, s, on_stop, mu, ml, iref_u, iref_l)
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
                dense_at(y, h, q, c_th, ytmp)
                fc = event_value(e, P, M, E, T, ytmp, s, on_stop, mu, ml, iref_u, iref_l)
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
            if b_th < best_theta:
                best_theta = b_th
                best = e

        if best < 0:
            t_new = t_next if last else t + h
            i_out = _fill_outputs(P, M, E, mu, ml, y, h, q, t, t_new, t_out, out, i_out, ytmp,
                                  False)
            z = sensor_lag(z, y[0], h, q, h, wc)
            t = t_new
            for c in range(NY):
                y[c] = ynew[c]
            h = h_next
            i_peak, p_peak = _peaks(E, mu, ml, y, i_peak, p_peak)
            if phase != PH_CATCH:
                if y[2] > iu_max:
                    iu_max = y[2]
                if y[3] > il_max:
                    il_max = y[3]
            continue

        # ---- an event at theta: redo the step to it -----------------------------------------
        h_ev = best_theta * h
        if h_ev > 0.0:
            rk_stages(P, M, E, y, h_ev, s, mu, ml, ks, ytmp, yev, 6)
            n_rhs += 5
        else:
            for c in range(NY):
                yev[c] = y[c]
        t_ev = t + h_ev
        i_out = _fill_outputs(P, M, E, mu, ml, y, h, q, t, t_ev, t_out, out, i_out, ytmp, False)
        if h_ev > 0.0:
            z = sensor_lag(z, y[0], h, q, h_ev, wc)
        t = t_ev
        for c in range(NY):
            y[c] = yev[c]
        i_peak, p_peak = _peaks(E, mu, ml, y, i_peak, p_peak)
        h = max(h_next, 1e-9) if h_ev > 0.0 else h
        if phase != PH_CATCH:
            if y[2] > iu_max:
                iu_max = y[2]
            if y[3] > il_max:
                il_max = y[3]

        if best == _EV_TURN:
            y[1] = 0.0
            if h_ev == 0.0:
                # the new direction is not sustained (|F| leaving Fs): the armature sticks
                s_new = 0
                t_marginal = t
            else:
                f = -P[P_K] * (y[0] - P[P_X0]) + net_force(P, M, y[0], y[2], y[3])
                s_new = rest_decision(P, f, 0)
            n_ev = _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_TURN if s_new != 0 else EV_STICK,
                        y[0], 0.0)
            s = s_new
        elif best == _EV_IMPACT:
            stop = s
            y[0] = x_max if s > 0 else x_min
            v_in = y[1]
            y[1] = -P[P_R] * v_in
            n_ev = _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_IMPACT, y[0], v_in)
            if phase == PH_CATCH and math.isnan(info[I_TSEAT]) and stop == C[C_CATCH_DIR]:
                info[I_TSEAT] = t
                info[I_VSEAT] = v_in
            f = -P[P_K] * (y[0] - P[P_X0]) + net_force(P, M, y[0], y[2], y[3])
            away = rest_decision(P, f, stop)
            if (abs(y[1]) < zeno_v and away == 0) or y[1] == 0.0:
                if away == 0:
                    y[1] = 0.0
                    s = 0
                    on_stop = stop
                    n_ev = _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_REST_ON_STOP, y[0], 0.0)
                    if phase == PH_CATCH and stop == C[C_CATCH_DIR]:
                        if math.isnan(info[I_THELD]):
                            info[I_THELD] = t
                            info[I_ESUP_HELD] = y[4]
                            info[I_ECU_HELD] = y[5]
                        if stop_when_held:
                            status = ST_HELD
                else:
                    y[1] = 0.0
                    s = away
            else:
                s = -stop
        elif best == _EV_SLIP:
            f = -P[P_K] * (y[0] - P[P_X0]) + net_force(P, M, y[0], y[2], y[3])
            s_new = 1 if f > 0.0 else -1
            if on_stop == s_new:
                s_new = -s_new
            n_ev = _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t,
                        EV_LEAVE_STOP if on_stop != 0 else EV_SLIP, y[0], 0.0)
            s = s_new
            on_stop = 0
        elif best == _EV_HYST_U:
            mu = hyst_next(mu, y[2], iref_u, hb, hb2)
            if iref_u <= 0.0 and mu == 0:
                y[2] = 0.0
            n_switch += 1
        elif best == _EV_HYST_L:
            ml = hyst_next(ml, y[3], iref_l, hb, hb2)
            if iref_l <= 0.0 and ml == 0:
                y[3] = 0.0
            n_switch += 1
        elif best == _EV_TARGET:
            entered = True
            info[I_TK] = t
            info[I_XK] = y[0]
            info[I_VK] = y[1]
            n_ev = _log(ev_t, ev_kind, ev_x, ev_v, n_ev, t, EV_TARGET, y[0], y[1])
            if T[T_TERMINAL] != 0.0:
                status = ST_TARGET
        if n_ev >= ev_t.size:
            status = ST_MAX_EVENTS

    X[X_T] = t
    X[X_X] = y[0]
    X[X_V] = y[1]
    X[X_IU] = y[2]
    X[X_IL] = y[3]
    X[X_Z] = z
    X[X_S] = s
    X[X_ONSTOP] = on_stop
    X[X_MU] = mu
    X[X_ML] = ml
    X[X_IREF_U] = iref_u
    X[X_IREF_L] = iref_l
    X[X_PHASE] = phase
    X[X_K] = k
    X[X_ENTERED] = 1.0 if entered else 0.0
    X[X_H] = h
    X[X_UREQ] = u_req
    X[X_XHAT] = xhat
    X[X_VHAT] = vhat
    X[X_ESUP] = y[4]
    X[X_ECU] = y[5]
    X[X_LMODE] = lmode
    info[I_NEVENTS] = n_ev
    info[I_NSTEPS] = n_steps
    info[I_NREJECT] = n_rej
    info[I_NRHS] = n_rhs
    info[I_NOUT] = i_out
    info[I_NREC] = n_rec
    info[I_NSWITCH] = n_switch
    info[I_IU_MAX] = iu_max
    info[I_IL_MAX] = il_max
    info[I_I_PEAK] = i_peak
    info[I_P_PEAK] = p_peak
    info[I_NSAMPLES] = k - k_first
    return status
