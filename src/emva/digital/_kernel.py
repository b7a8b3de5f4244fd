"""Compiled event-driven simulator of the sampled (digital) EMVA loop (private).

This plant runs on the simulator core (:mod:`emva._core`, whose rules hold:
tableau, step control, event location, the redone step with the landing on
a stop, the accumulation sum, the buffers); here is only what differs from
the ideal plant (:mod:`emva._kernel`). The public wrapper is
:mod:`emva.digital.loop`. In numbered rules:

1. Continuous state ``y = (x, v, i_u, i_l)``: position, velocity and the two
   coil currents. Between events the vector field is smooth: the direction
   of motion ``s``, the stop contact, the hysteresis mode of each coil
   (+1 supply, 0 freewheel, -1 reverse supply) and the held current
   references are frozen discrete states.
2. Time events: the sample instants ``t0 + k Ts`` and ``t_end``.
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
   currents jump to the references. A control law is one function of the
   measured state here (:func:`law_force`); it reaches the plant through the
   inversion.
5. State events beyond the core's turning point, impact and target entry
   (of the *true* state): slip while at rest (the net force reaches ``Fs``)
   and each coil's hysteresis switch. The transition at an event is forced
   (the mode the event stands for), never re-decided from a numerically
   marginal sign.
6. At ``v = 0`` the applied force does not depend on the direction of motion
   between samples, so the Filippov decision is: slip towards the net force
   when ``|F| > Fs`` (away from a stop only), otherwise stick. While stuck
   the currents keep evolving and the slip event watches the net force. A
   new direction that reverses at once (``|F|`` just at ``Fs`` and falling)
   is a stick; a stick that starts with ``|F|`` at ``Fs`` slips at once only
   if ``|F|`` is still growing, and not twice at the same instant.
7. Impacts ``v -> -r v``. A rebound slower than ``zeno_v``, or any
   rebound once three successive impacts show one geometric series, with the
   net force holding the armature ends in rest on the stop after the core's
   accumulation time (core rule 6), cut at the next sample instant (where the controller
   may change the force); over that time the sensor and, with the coil
   actuator, the currents relax in closed form at the fixed gap.
8. Coil ``k``: ``L(g) di/dt = m_k V - R i - i L'(g) dg/dt`` with
   ``L(g) = L_leak + L_c / (g + L_g0)``; the reverse mode ends at
   ``i = iref`` (at ``i = 0`` for a switched-off coil: the bridge diodes
   block a negative current).
9. The run ends with a status (the core's); the whole state is written back
   to ``X`` and ``W`` so a later call continues it.
10. Energy: two quadrature states ride along, ``y[4] = int p_supply dt``
    with ``p_supply = V (m_u i_u + m_l i_l)`` (the reverse mode returns
    energy to the supply) and ``y[5] = int R (i_u^2 + i_l^2) dt`` (copper
    loss); with the ideal actuator both are the copper loss. They are
    integrated by the same stages but left out of the step-size control, so
    the trajectory is the same with or without them.
11. Soft landing (``C[C_CATCH] = CATCH_SOFT``): the catch phase runs the law of
    :mod:`emva._landing_law` once per sample with its parameters ``LP``; its
    mode lives in ``X[X_LMODE]``. The catch starts when the estimate with its
    lags taken out (the law's rule 6) is inside the detection ellipse.
"""

import math

import numba as nb
import numpy as np

from .. import _core as core
from .. import _layout as L
from .._force import current_for, force_ig
from .._kernel import friction_moving
from .._landing_law import MODE_APPROACH, bench_step, compensated
from .._strategy_laws import square_wave

# -- slots of this plant (the core's first: emva._core, rule 1) ------------------------
# coil / actuator
E_R, E_LS, E_LC, E_LG, E_V, E_H, E_H2, E_IREF_MAX, E_ACT = range(9)
E_SIZE = 9
ACT_COIL, ACT_IDEAL = 0, 1

# sensor and sampling
S_TS, S_WC, S_SIGMA, S_Q, S_RANGE, S_OFFSET = range(6)
S_SIZE = 6

# controller: the catch current and the detection ellipse after the core's slots
C_CATCH_I, C_DET_XC, C_DET_RX, C_DET_RV = range(L.C_CORE_SIZE, L.C_CORE_SIZE + 4)
C_SIZE = L.C_CORE_SIZE + 4

# state carried between calls
(X_T, X_X, X_V, X_IU, X_IL, X_Z, X_S, X_ONSTOP, X_MU, X_ML, X_IREF_U, X_IREF_L, X_PHASE,
 X_K, X_T0, X_KICK_T0, X_ENTERED, X_H, X_UREQ, X_XHAT, X_VHAT, X_ESUP, X_ECU,
 X_LMODE) = range(24)
X_SIZE = 24

# info beyond the core's
(I_NREC, I_NSWITCH, I_TDET, I_XDET, I_VDET, I_IU_MAX, I_IL_MAX, I_TSEAT, I_VSEAT, I_THELD,
 I_NSAMPLES, I_ESUP_DET, I_ECU_DET, I_ESUP_HELD, I_ECU_HELD, I_I_PEAK,
 I_P_PEAK) = range(L.I_CORE_SIZE, L.I_CORE_SIZE + 17)
I_SIZE = L.I_CORE_SIZE + 17

# sample record columns
R_T, R_XHAT, R_VHAT, R_UREQ, R_IREF_U, R_IREF_L, R_LMODE = range(7)
R_SIZE = 7

# sample columns: the state (x, v, i_u, i_l), then the net force, the cumulative supply
# energy and the supply power
OUT_IU, OUT_IL, OUT_U, OUT_ESUP, OUT_PSUP = 2, 3, 4, 5, 6
OUT_SIZE = 7
N_Y = 6  # state components: x, v, i_u, i_l, then the energy quadratures (rule 10)
N_STATE = 4  # the components in the step-size control and the state sample columns

# local event slots (turning point before impact: core rule 4)
_EV_TURN, _EV_IMPACT, _EV_TARGET, _EV_SLIP, _EV_HYST_U, _EV_HYST_L = range(6)
_N_EV = 6

@nb.njit(cache=True, inline="always")
def net_force(P, M, x, iu, il):
    """u = F(i_l, xM - x) - F(i_u, x): positive opens."""
    return force_ig(M, il, P[L.P_XM] - x) - force_ig(M, iu, x)


# -- coils -----------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def coil_didt(E, mode, i, g, gdot):
    d = g + E[E_LG]
    L = E[E_LS] + E[E_LC] / d
    dLdg = -E[E_LC] / (d * d)
    return (mode * E[E_V] - E[E_R] * i - i * dLdg * gdot) / L


@nb.njit(cache=True, inline="always")
def coil_relax(E, mode, i, g, dt):
    """Current after ``dt`` at a fixed gap ``g`` (the armature at rest): first order."""
    L = E[E_LS] + E[E_LC] / (g + E[E_LG])
    i_inf = mode * E[E_V] / E[E_R]
    i_new = i_inf + (i - i_inf) * math.exp(-E[E_R] * dt / L)
    return i_new if i_new > 0.0 else 0.0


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
    gl = P[L.P_XM] - x
    if s != 0:
        u = force_ig(M, y[3], gl) - force_ig(M, y[2], x)
        out[0] = v
        out[1] = (-P[L.P_K] * (x - P[L.P_X0]) - friction_moving(P, s, v) + u) / P[L.P_M]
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
def drawn_power(E, mu, ml, iu, il):
    """Supply power with the coil actuator, the copper loss with the ideal one (rule 10)."""
    if E[E_ACT] == ACT_COIL:
        return supply_power(E, mu, ml, iu, il)
    return E[E_R] * (iu * iu + il * il)


@nb.njit(cache=True, inline="always")
def rest_decision(P, f, on_stop):
    """Filippov at v = 0 with a direction-independent force: +1, -1 or 0."""
    fs = P[L.P_FS]
    if f > fs and on_stop != 1:
        return 1
    if f < -fs and on_stop != -1:
        return -1
    return 0


@nb.njit(cache=True, inline="always")
def slip_value(P, f, on_stop):
    fs = P[L.P_FS]
    if on_stop == 1:
        return f + fs
    if on_stop == -1:
        return fs - f
    return fs - abs(f)


# -- integrator pieces -------------------------------------------------------------------
@nb.njit(cache=True)
def rk_stages(P, M, E, y, h, s, mu, ml, ks, ytmp, ynew):
    """Stages 2-6 of Dormand-Prince (ks[0] = f(y) on entry); ynew = the 5th-order result."""
    for st in range(1, 6):
        for c in range(N_Y):
            ytmp[c] = core.dp_arg(st, y[c], h, ks[0, c], ks[1, c], ks[2, c], ks[3, c], ks[4, c],
                                  0.0)
        rhs(P, M, E, ytmp, s, mu, ml, ks[st])
    for c in range(N_Y):
        ynew[c] = core.dp_arg(6, y[c], h, ks[0, c], ks[1, c], ks[2, c], ks[3, c], ks[4, c],
                              ks[5, c])


@nb.njit(cache=True, inline="always")
def dense_at(y, h, q, theta, out):
    for c in range(N_Y):
        out[c] = core.dense_eval(y[c], h, q, c, theta)


@nb.njit(cache=True)
def sensor_lag(z0, x0, h, q, span, wc):
    """Sensor state after ``span`` seconds along the step's x polynomial (rule 3)."""
    c1 = q[0, 0]
    c2 = q[0, 1] / h
    c3 = q[0, 2] / (h * h)
    c4 = q[0, 3] / (h * h * h)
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
def sensor_hold(z, x, dt, wc):
    """Sensor state after ``dt`` with the armature at rest at ``x``."""
    if wc > 0.0:
        return x + (z - x) * math.exp(-wc * dt)
    return x


@nb.njit(cache=True, inline="always")
def event_value(kind, P, M, E, T, y, s, on_stop, mu, ml, iref_u, iref_l):
    if kind == _EV_TURN:
        return core.turn_value(s, y[1])
    if kind == _EV_IMPACT:
        return core.stop_gap(P, s, y[0])
    if kind == _EV_TARGET:
        return core.target_level(T, y[0], y[1])
    if kind == _EV_SLIP:
        f = -P[L.P_K] * (y[0] - P[L.P_X0]) + net_force(P, M, y[0], y[2], y[3])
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
def law_force(P, C, t, xhat, vhat):
    law = int(C[L.C_LAW])
    if law == L.LAW_RESONANCE:  # strategy hook: open loop, read at the sample instant
        return square_wave(t, C[L.C_WAVE_F], C[L.C_WAVE_FREQ], C[L.C_WAVE_DUTY],
                           C[L.C_WAVE_PHASE])
    if law == L.LAW_NONE or abs(vhat) <= C[L.C_EPS]:
        return 0.0
    u = C[L.C_K] if vhat > 0.0 else -C[L.C_K]
    if law == L.LAW_ENERGY:
        d = xhat - P[L.P_X0]
        if 0.5 * P[L.P_M] * vhat * vhat + 0.5 * P[L.P_K] * d * d > C[L.C_ESTAR]:
            u = -u
    return u


@nb.njit(cache=True)
def _fill_outputs(P, M, E, mu, ml, y, h, q, t, t_hi, t_out, out, i_out):
    """Samples of the step [t, t + h] up to t_hi (h = 0: the state held); returns the next row."""
    i0 = i_out
    i_out = core.fill_samples(t_out, out, i_out, t, t_hi, h, y, q, N_STATE)
    for i in range(i0, i_out):
        out[i, OUT_U] = net_force(P, M, out[i, L.OUT_X], out[i, OUT_IU], out[i, OUT_IL])
        out[i, OUT_ESUP] = (core.dense_eval(y[4], h, q, 4, (t_out[i] - t) / h) if h > 0.0
                            else y[4])
        out[i, OUT_PSUP] = drawn_power(E, mu, ml, out[i, OUT_IU], out[i, OUT_IL])
    return i_out


@nb.njit(cache=True, inline="always")
def _peaks(E, mu, ml, y, i_peak, p_peak):
    """Running peaks of the coil current and of the supply power (rule 10)."""
    if y[2] > i_peak:
        i_peak = y[2]
    if y[3] > i_peak:
        i_peak = y[3]
    pw = drawn_power(E, mu, ml, y[2], y[3])
    if pw > p_peak:
        p_peak = pw
    return i_peak, p_peak


# -- the kernel ---------------------------------------------------------------------------
@nb.njit(cache=True)
def digital_kernel(P, M, E, S, C, LP, T, O, B, A, X, W, noise, t_end, t_out, out, rec,
                   ev_t, ev_kind, ev_x, ev_v, info):
    rtol = O[L.O_RTOL]
    h_max = O[L.O_HMAX]
    max_steps = int(O[L.O_MAX_STEPS])
    etol = O[L.O_EVENT_TOL]
    zeno_v = O[L.O_ZENO_V]
    stop_when_held = O[L.O_STOP_WHEN_HELD] != 0.0
    coil = E[E_ACT] == ACT_COIL
    hb = E[E_H]
    hb2 = E[E_H2]
    ts = S[S_TS]
    wc = S[S_WC]
    x_min = P[L.P_XMIN]
    x_max = P[L.P_XMAX]
    atol = np.array([O[L.O_ATOL_X], O[L.O_ATOL_V], O[L.O_ATOL_I], O[L.O_ATOL_I]])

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
    kick_end = C[L.C_KICK_T] * C[L.C_KICK_N]

    ks = np.zeros((7, N_Y))
    q = np.zeros((N_Y, 4))
    ytmp = np.zeros(N_Y)
    ynew = np.zeros(N_Y)
    yev = np.zeros(N_Y)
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
    status = L.ST_RUNNING
    t_marginal = -np.inf
    n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, L.EV_START, y[0], y[1])

    while status == L.ST_RUNNING:
        t_sample = t0 + k * ts
        # ---- the controller runs at a sample instant (rule 4) -------------------------
        if t >= t_sample:
            j = k - k_first
            nk = noise[j] if j < noise.size else 0.0
            xhat = measure(P, S, z, nk)
            vhat = iir_step(B, A, W, xhat)
            k += 1
            if phase == L.PH_KICK and t - kick_t0 >= kick_end - 1e-15:
                phase = L.PH_KEYON
                n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, L.EV_KICK_END, y[0], y[1])
            if phase == L.PH_KEYON and C[L.C_CATCH] != 0.0:
                x_det, v_det = xhat, vhat
                if C[L.C_CATCH] == L.CATCH_SOFT:
                    # the soft catch looks at the state with the estimate's lags taken
                    # out (rule 11): a lagging speed can keep the estimate out of the
                    # ellipse while the valve is in it
                    xd = min(max(xhat, x_min), x_max)
                    s_d = 1 if vhat > 0.0 else (-1 if vhat < 0.0 else 0)
                    x_det, v_det = compensated(LP, xhat, vhat, net_force(P, M, xd, y[2], y[3]),
                                               friction_moving(P, s_d, vhat))
                a_ = (x_det - C[C_DET_XC]) / C[C_DET_RX]
                b_ = v_det / C[C_DET_RV]
                if a_ * a_ + b_ * b_ <= 1.0:
                    phase = L.PH_CATCH
                    info[I_TDET] = t
                    info[I_XDET] = xhat
                    info[I_VDET] = vhat
                    info[I_ESUP_DET] = y[4]
                    info[I_ECU_DET] = y[5]
                    lmode = MODE_APPROACH
                    n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, L.EV_CATCH_START,
                                          y[0], y[1])
            xg = xhat
            if xg < x_min:
                xg = x_min
            elif xg > x_max:
                xg = x_max
            if phase == L.PH_CATCH and C[L.C_CATCH] != L.CATCH_SOFT:
                u_req = 0.0
                ic = C[C_CATCH_I] if C[C_CATCH_I] < E[E_IREF_MAX] else E[E_IREF_MAX]
                if C[L.C_CATCH_DIR] > 0.0:
                    iref_l = ic
                    iref_u = 0.0
                else:
                    iref_u = ic
                    iref_l = 0.0
            else:
                if phase == L.PH_KICK:
                    u_req = C[L.C_KICK_DIR] * C[L.C_KICK_F]
                    if t - kick_t0 >= C[L.C_KICK_T] - 1e-15:
                        u_req = -u_req
                elif phase == L.PH_CATCH:  # soft landing (rule 11)
                    s_hat = 1 if vhat > 0.0 else (-1 if vhat < 0.0 else 0)
                    lmode, u_req = bench_step(
                        LP, M, lmode, xhat, vhat, y[3] if C[L.C_CATCH_DIR] > 0.0 else y[2],
                        net_force(P, M, xg, y[2], y[3]), law_force(P, C, t, xhat, vhat),
                        friction_moving(P, s_hat, vhat))
                else:
                    u_req = law_force(P, C, t, xhat, vhat)
                iref_u = 0.0
                iref_l = 0.0
                if u_req > 0.0:
                    iref_l = min(current_for(M, u_req, P[L.P_XM] - xg), E[E_IREF_MAX])
                elif u_req < 0.0:
                    iref_u = min(current_for(M, -u_req, xg), E[E_IREF_MAX])
            if n_rec < rec.shape[0]:
                rec[n_rec, R_T] = t
                rec[n_rec, R_XHAT] = xhat
                rec[n_rec, R_VHAT] = vhat
                rec[n_rec, R_UREQ] = u_req
                rec[n_rec, R_IREF_U] = iref_u
                rec[n_rec, R_IREF_L] = iref_l
                rec[n_rec, R_LMODE] = lmode if phase == L.PH_CATCH else -1
                n_rec += 1
            if coil:
                mu = hyst_mode(mu, y[2], iref_u, hb, hb2)
                ml = hyst_mode(ml, y[3], iref_l, hb, hb2)
            else:
                y[2] = iref_u
                y[3] = iref_l
            if s == 0:
                f = -P[L.P_K] * (y[0] - P[L.P_X0]) + net_force(P, M, y[0], y[2], y[3])
                s_new = rest_decision(P, f, on_stop)
                if k == k_first + 1:
                    # the run's first sample decides the initial direction, as the ideal
                    # plant does at its start: a stick is logged, a departure is not
                    if s_new == 0:
                        n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t,
                                         L.EV_REST_ON_STOP if on_stop != 0 else L.EV_STICK, y[0],
                                         0.0)
                elif s_new != 0:
                    n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t,
                                     L.EV_LEAVE_STOP if on_stop != 0 else L.EV_SLIP, y[0], 0.0)
                if s_new != 0:
                    s = s_new
                    on_stop = 0
            if phase != L.PH_CATCH:
                if y[2] > iu_max:
                    iu_max = y[2]
                if y[3] > il_max:
                    il_max = y[3]
            continue

        t_next = t_sample if t_sample < t_end else t_end
        if t >= t_end:
            status = L.ST_COMPLETED if s != 0 else (L.ST_HELD if on_stop != 0 else L.ST_REST)
            break

        # ---- nothing moves before the next time event --------------------------------------
        quiet = s == 0 and (not coil or (y[2] == 0.0 and y[3] == 0.0 and iref_u == 0.0
                                         and iref_l == 0.0))
        if quiet:
            i_out = _fill_outputs(P, M, E, mu, ml, y, 0.0, q, t, t_next, t_out, out, i_out)
            z = sensor_hold(z, y[0], t_next - t, wc)
            t = t_next
            continue

        # ---- one Dormand-Prince step on the frozen discrete state --------------------------
        h, last = core.clamp_step(t, h, h_max, t_next)
        status = core.step_status(t, h, last, n_steps, n_rej, max_steps)
        if status != L.ST_RUNNING:
            break
        rhs(P, M, E, y, s, mu, ml, ks[0])
        rk_stages(P, M, E, y, h, s, mu, ml, ks, ytmp, ynew)
        rhs(P, M, E, ynew, s, mu, ml, ks[6])
        n_rhs += 7
        # the norm over the integrated components (the ideal actuator's currents are
        # set at the samples, not integrated)
        n_int = N_STATE if coil else 2
        sq = 0.0
        for c in range(n_int):
            sq += core.dp_err_sq(h, y[c], ynew[c], ks[0, c], ks[2, c], ks[3, c], ks[4, c], ks[5, c],
                            ks[6, c], atol[c], rtol)
        err = core.dp_err_norm(sq, n_int)
        h_next, accepted, n_steps, n_rej = core.step_control(h, err, n_steps, n_rej)
        if not accepted:
            h = h_next
            continue
        for c in range(N_Y):
            for jj in range(4):
                q[c, jj] = core.dp_dense_coef(jj, ks[0, c], ks[2, c], ks[3, c], ks[4, c], ks[5, c],
                                         ks[6, c])

        # ---- events on [t, t + h] ----------------------------------------------------------
        active[:] = False
        if s != 0:
            active[_EV_TURN] = True
            active[_EV_IMPACT] = True
        else:
            active[_EV_SLIP] = True
        if T[L.T_ON] != 0.0 and not entered:
            active[_EV_TARGET] = True
        if coil:
            active[_EV_HYST_U] = True
            active[_EV_HYST_L] = True
        best_theta = 2.0
        best = -1
        theta_turn = -1.0  # a turning point inside the step, if any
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
            elif e == _EV_IMPACT and theta_turn > 0.0:
                # past the stop and back within the step (core rule 4)
                x_turn = core.dense_eval(y[0], h, q, 0, theta_turn)
                hi = core.impact_bracket(P, s, x_turn, theta_turn)
            elif e == _EV_TARGET and core.target_near(T, y[0], ynew[0], y[1], ynew[1], h):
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
            a_th, b_th, fa, fb, keep = lo, hi, glo, ghi, 0
            for _it in range(200):
                if (b_th - a_th) * h <= etol:
                    break
                c_th = core.illinois_guess(a_th, b_th, fa, fb)
                dense_at(y, h, q, c_th, ytmp)
                fc = event_value(e, P, M, E, T, ytmp, s, on_stop, mu, ml, iref_u, iref_l)
                a_th, b_th, fa, fb, keep = core.illinois_update(a_th, b_th, fa, fb, keep, c_th, fc)
            if e == _EV_TURN:
                theta_turn = b_th
            best_theta, best = core.earliest(best_theta, best, b_th, e)

        if best < 0:
            t_new = t_next if last else t + h
            i_out = _fill_outputs(P, M, E, mu, ml, y, h, q, t, t_new, t_out, out, i_out)
            z = sensor_lag(z, y[0], h, q, h, wc)
            t = t_new
            for c in range(N_Y):
                y[c] = ynew[c]
            h = h_next
            i_peak, p_peak = _peaks(E, mu, ml, y, i_peak, p_peak)
            if phase != L.PH_CATCH:
                if y[2] > iu_max:
                    iu_max = y[2]
                if y[3] > il_max:
                    il_max = y[3]
            continue

        # ---- an event at theta: redo the step to it -----------------------------------------
        h_ev = best_theta * h
        if h_ev > 0.0:
            # for an impact, Newton steps on the redone step land it on the stop
            for _newton in range(3):
                rk_stages(P, M, E, y, h_ev, s, mu, ml, ks, ytmp, yev)
                n_rhs += 5
                dt_fix = (core.landing_dt(P, s, yev[0], yev[1], h_ev, h)
                          if best == _EV_IMPACT else 0.0)
                if dt_fix == 0.0:
                    break
                h_ev += dt_fix
        else:
            for c in range(N_Y):
                yev[c] = y[c]
        t_ev = t + h_ev
        i_out = _fill_outputs(P, M, E, mu, ml, y, h, q, t, t_ev, t_out, out, i_out)
        if h_ev > 0.0:
            z = sensor_lag(z, y[0], h, q, h_ev, wc)
        t = t_ev
        for c in range(N_Y):
            y[c] = yev[c]
        i_peak, p_peak = _peaks(E, mu, ml, y, i_peak, p_peak)
        h = max(h_next, 1e-9) if h_ev > 0.0 else h
        if phase != L.PH_CATCH:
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
                f = -P[L.P_K] * (y[0] - P[L.P_X0]) + net_force(P, M, y[0], y[2], y[3])
                s_new = rest_decision(P, f, 0)
            n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t,
                             L.EV_TURN if s_new != 0 else L.EV_STICK, y[0], 0.0)
            s = s_new
        elif best == _EV_IMPACT:
            stop = s
            y[0] = x_max if s > 0 else x_min
            v_in = y[1]
            y[1] = -P[L.P_R] * v_in
            n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, L.EV_IMPACT, y[0], v_in)
            if phase == L.PH_CATCH and math.isnan(info[I_TSEAT]) and stop == C[L.C_CATCH_DIR]:
                info[I_TSEAT] = t
                info[I_VSEAT] = v_in
            f = -P[L.P_K] * (y[0] - P[L.P_X0]) + net_force(P, M, y[0], y[2], y[3])
            away = rest_decision(P, f, stop)
            dt_acc = -1.0
            if away == 0 and P[L.P_R] < 1.0 and y[1] != 0.0 and abs(y[1]) >= zeno_v:
                # an accumulation faster than zeno_v, seen in the impacts (core rule 6)
                dt_acc = core.accumulation_from_log(ev_t, ev_kind, ev_x, ev_v, n_ev - 1, t,
                                                    y[0], v_in)
                if dt_acc > t_next - t:
                    dt_acc = -1.0  # the controller may change the force first: bounce on
            if (abs(y[1]) < zeno_v and away == 0) or y[1] == 0.0 or dt_acc >= 0.0:
                if away == 0:
                    # sum the remaining impacts (core rule 6), up to the next sample
                    # instant, where the controller may change the force
                    dt_z = min(dt_acc if dt_acc >= 0.0 else
                               core.zeno_time(y[1], abs(f) / P[L.P_M], P[L.P_R]), t_next - t)
                    y[1] = 0.0
                    s = 0
                    on_stop = stop
                    if dt_z > 0.0:
                        i_out = _fill_outputs(P, M, E, mu, ml, y, 0.0, q, t, t + dt_z, t_out,
                                              out, i_out)
                        z = sensor_hold(z, y[0], dt_z, wc)
                        if coil:
                            y[2] = coil_relax(E, mu, y[2], y[0], dt_z)
                            y[3] = coil_relax(E, ml, y[3], P[L.P_XM] - y[0], dt_z)
                        t += dt_z
                    n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, L.EV_REST_ON_STOP,
                                          y[0], 0.0)
                    if phase == L.PH_CATCH and stop == C[L.C_CATCH_DIR]:
                        if math.isnan(info[I_THELD]):
                            info[I_THELD] = t
                            info[I_ESUP_HELD] = y[4]
                            info[I_ECU_HELD] = y[5]
                        if stop_when_held:
                            status = L.ST_HELD
                else:
                    y[1] = 0.0
                    s = away
            else:
                s = -stop
        elif best == _EV_SLIP:
            f = -P[L.P_K] * (y[0] - P[L.P_X0]) + net_force(P, M, y[0], y[2], y[3])
            s_new = 1 if f > 0.0 else -1
            if on_stop == s_new:
                s_new = -s_new
            n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t,
                        L.EV_LEAVE_STOP if on_stop != 0 else L.EV_SLIP, y[0], 0.0)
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
            info[L.I_TK] = t
            info[L.I_XK] = y[0]
            info[L.I_VK] = y[1]
            n_ev = core.log_event(ev_t, ev_kind, ev_x, ev_v, n_ev, t, L.EV_TARGET, y[0], y[1])
            if T[L.T_TERMINAL] != 0.0:
                status = L.ST_TARGET
        if n_ev >= ev_t.size:
            status = L.ST_MAX_EVENTS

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
    core.write_info(info, n_ev, n_steps, n_rej, n_rhs, i_out, t, y[0], y[1])
    info[I_NREC] = n_rec
    info[I_NSWITCH] = n_switch
    info[I_IU_MAX] = iu_max
    info[I_IL_MAX] = il_max
    info[I_I_PEAK] = i_peak
    info[I_P_PEAK] = p_peak
    info[I_NSAMPLES] = k - k_first
    return status
