"""Compiled soft-landing law of the catch phase (private; public side: :mod:`emva.landing`).

The contract, in numbered rules:

1. Coordinates towards the catching stop: ``d = sigma (x_stop - x) >= 0``
   (distance left) and ``w = sigma v`` (speed towards the stop), ``sigma =
   +1`` for the open stop. Everything the law needs is in its parameter
   array ``L`` (layout below), packed by :class:`emva.landing.LandingLaw`;
   this module imports no simulator.
2. Reference: ``w_ref(d) = v_c + lambda d``, a speed that falls linearly with
   the distance to ``v_c`` at contact (time to the stop from ``d``:
   ``ln(1 + lambda d / v_c) / lambda``).
3. Tracking: the error ``e = w - w_ref(d)`` obeys ``de/dt = -kappa e``; the
   force that does this cancels the spring and the friction (given by the
   caller for the direction of motion): ``u = k (x - x0) + Ff + m sigma
   (-lambda w - kappa e)``. The caller clips it to what the coils can give.
4. Holding: on the stop the catching coil pulls with ``F_hold`` = ``(1 +
   margin)`` times the spring force there (static friction is not counted
   on: it can act either way). The tracking law of rule 3 also holds at rest
   within ``d_contact`` of the stop.
5. The virtual bench (:func:`bench_step`, once per sample) plans instead of
   tracking at once: its coil cannot follow a force request (the current
   rises at ``(V - R i - i L_c w / (g + L_g0)^2) / L(g)``, a few amperes per
   millisecond near the stop, and the motional voltage eats the supply at
   speed), and an armature that touches the stop with less than the current
   ``i_bal`` balancing the springs there is pulled off again. Every sample
   therefore plans the rest of the approach by shooting (:func:`flight`
   integrates the armature together with the catching coil from its
   measured current): the coil is driven to a level and, from a switch
   time on, made to track the speed ``v_plan`` into the stop
   (:func:`track_current`: spring, friction and the speed error cancelled,
   the balance current that falls as the gap closes). :func:`plan` tries
   ``N_SWITCH + 1`` switch times, each with the least level that arrives at
   ``v_plan`` (:func:`plan_level`), and keeps the slowest contact among the
   plans that touch with at least ``i_bal``. The plan is renewed every
   sample (the plan is the feedback). Modes: ``APPROACH`` (the key-on law
   keeps pumping while the stop is out of reach even at the current limit,
   or while the armature moves away), ``PLAN`` (the planned level),
   ``TRACK`` (the switch is due: the tracking current, kept until held once
   slower than ``2 v_plan``; a bounce comes back under it) and ``HOLD`` (within ``d_contact`` of the
   stop: the holding current of rule 4). ``PLAN -> APPROACH`` when the
   armature turns back before the stop; ``TRACK -> APPROACH`` only if it
   moves away and neither tracking nor the holding current brings it back;
   ``HOLD -> TRACK`` if it is knocked off by more than ``4 d_contact``.
6. Delays are compensated before the law. The velocity estimate lags by
   ``tau`` (the estimator's delay plus the lead below) and is moved ahead
   with the model acceleration of the measured currents, ``v + a tau``; the
   reading lags only by the sensor and the zero-order hold (``lead``: the
   sensor's time constant and half a sample), ``x + v lead``.
"""

import math

import numba as nb
import numpy as np

from ._force import current_for, force_ig

# -- parameter array ---------------------------------------------------------------
(L_M, L_K, L_X0, L_XSTOP, L_DIR, L_GSTOP, L_VC, L_LAM, L_KAPPA, L_FHOLD, L_TAU, L_DCONTACT,
 L_VPLAN, L_FC, L_FS, L_VS, L_DELTA, L_B, L_R, L_V, L_LS, L_LC, L_LG, L_IMAX, L_DT_PRED,
 L_T_PRED, L_LEAD, L_IHOLD, L_IBAL, L_TS, L_INSTANT) = range(31)
L_SIZE = 31

MODE_APPROACH, MODE_PLAN, MODE_HOLD, MODE_TRACK = 0, 1, 2, 3
N_SWITCH = 10  # switch times a plan tries


@nb.njit(cache=True, inline="always")
def reference_speed(L, d):
    """Rule 2: the speed towards the stop wanted at distance ``d``."""
    if d < 0.0:
        d = 0.0
    return L[L_VC] + L[L_LAM] * d


@nb.njit(cache=True)
def track_force(L, x, v, friction):
    """Rule 3: net magnetic force (positive opens) that tracks the reference."""
    sigma = L[L_DIR]
    d = sigma * (L[L_XSTOP] - x)
    if v == 0.0 and d <= L[L_DCONTACT]:
        # at rest within the contact distance: hold (static friction would keep a
        # tracking force that small off the stop)
        return hold_force(L)
    w = sigma * v
    e = w - reference_speed(L, d)
    wdot = -L[L_LAM] * w - L[L_KAPPA] * e
    return L[L_K] * (x - L[L_X0]) + friction + L[L_M] * sigma * wdot


@nb.njit(cache=True)
def hold_force(L):
    """Rule 4, signed (positive opens)."""
    return L[L_DIR] * L[L_FHOLD]


@nb.njit(cache=True, inline="always")
def stribeck(L, w):
    """Model friction magnitude at speed ``w`` (Coulomb, Stribeck rise, viscous)."""
    aw = abs(w)
    return (L[L_FC] + (L[L_FS] - L[L_FC]) * math.exp(-(aw / L[L_VS]) ** L[L_DELTA])
            + L[L_B] * aw)


@nb.njit(cache=True)
def track_current(L, M, d, w):
    """Rule 5: the current that coasts the armature in at ``v_plan``.

    The force cancels the spring and the friction and makes the speed error
    decay at ``kappa``; below the stop's gap it is the balance current, which
    falls as the gap closes (the coil lowers a current quickly). Slower than
    a quarter of ``v_plan`` the armature may be stuck (static friction holds
    it against a force that small): the friction counted rises to ``1.2 Fs``
    at standstill, enough to break it away.
    """
    s0 = L[L_DIR] * (L[L_XSTOP] - L[L_X0])
    fric = stribeck(L, w)
    slow = 0.25 * L[L_VPLAN]
    if w < slow and 1.2 * L[L_FS] > fric:
        # blend to the breakaway force as the speed falls to zero
        blend = 1.0 if w <= 0.0 else 1.0 - w / slow
        fric += blend * (1.2 * L[L_FS] - fric)
    f = L[L_K] * (s0 - d) + fric + L[L_M] * L[L_KAPPA] * (L[L_VPLAN] - w)
    i = current_for(M, f, L[L_GSTOP] + d)
    return i if i < L[L_IMAX] else L[L_IMAX]


@nb.njit(cache=True, inline="always")
def _accel(L, M, d, w, i):
    """Acceleration towards the stop at distance ``d``, speed ``w``, catching current ``i``."""
    s0 = L[L_DIR] * (L[L_XSTOP] - L[L_X0])  # spring stretch at the stop, towards it
    fric = stribeck(L, w)  # with the Stribeck rise: a slow approach can stall
    if w < 0.0:
        fric = -fric
    return (force_ig(M, i, L[L_GSTOP] + d) - L[L_K] * (s0 - d) - fric) / L[L_M]


@nb.njit(cache=True)
def flight(L, M, d, w, i, i_ref, t_switch):
    """One predicted approach: ``(speed at the stop or -1 if it turns back, duration, current)``.

    From distance ``d``, speed ``w`` (towards the stop; negative: moving away,
    the flight counts once it turns) and coil current ``i``, the catching coil
    driven to ``i_ref`` and, from ``t_switch`` on, to :func:`track_current`: the current
    rises under the full supply through ``L(g)`` less the motional voltage
    of the closing gap, falls through the reverse supply, and once at its
    reference stays there while the supply can hold it (an ideal actuator,
    ``L_INSTANT``: at its reference at once). Spring, Coulomb and
    viscous friction (with the Stribeck rise at low speed) oppose.
    Velocity Verlet with steps of ``L_DT_PRED`` near the stop (up to four
    times that far from it) over at most ``L_T_PRED`` seconds (a planning
    prediction, not the simulation).
    """
    dt = L[L_DT_PRED]
    n = int(L[L_T_PRED] / dt) + 1
    t = 0.0
    approaching = w > 0.0  # moving away first (a bounce): the flight may still come back
    a = _accel(L, M, d, w, i)
    for _ in range(n):
        if t >= L[L_T_PRED]:
            break
        # far from the stop a step may cover up to 5 % of the distance left (at most
        # four base steps); near it, the base step
        h = 0.05 * d / abs(w) if w != 0.0 else dt
        h = dt if h < dt else (4.0 * dt if h > 4.0 * dt else h)
        target = track_current(L, M, d, w) if t >= t_switch else i_ref
        gl = L[L_GSTOP] + d + L[L_LG]
        ind = L[L_LS] + L[L_LC] / gl
        emf = i * L[L_LC] * w / (gl * gl)
        if i < target:
            di = (L[L_V] - L[L_R] * i - emf) / ind
        elif i > target:
            di = (-L[L_V] - L[L_R] * i - emf) / ind
        else:
            di = (L[L_V] - L[L_R] * i - emf) / ind
            if di > 0.0:
                di = 0.0
        i_new = i + h * di
        if (i < target < i_new) or (i > target > i_new) or L[L_INSTANT] != 0.0:
            i_new = target  # reached, or an ideal actuator (no coil dynamics)
        i_new = i_new if i_new > 0.0 else 0.0
        # velocity Verlet (second order): drift with the old acceleration, kick with
        # the mean of the old and the new (friction at the predicted speed)
        d_new = d - (w + 0.5 * a * h) * h
        a_new = _accel(L, M, d_new, w + a * h, i_new)
        a_mean = 0.5 * (a + a_new)
        if d_new <= 0.0:  # the stop within this step: the speed there
            w2 = w * w + 2.0 * a_mean * d
            return (math.sqrt(w2) if w2 > 0.0 else 0.0), t + h, i_new
        w += a_mean * h
        d, i, a = d_new, i_new, a_new
        t += h
        if w > 0.0:
            approaching = True
        elif approaching:
            return -1.0, t, i
    return -1.0, t, i


@nb.njit(cache=True)
def predict_contact(L, M, d, w, i, i_ref):
    """Contact speed (or -1: it turns back) with the coil driven to ``i_ref`` throughout."""
    return flight(L, M, d, w, i, i_ref, np.inf)[0]


@nb.njit(cache=True)
def plan_level(L, M, d, w, i, t_switch):
    """Rule 5: the least level in ``[0, L_IMAX]`` arriving at ``v_plan``, switching at ``t_switch``.

    Returns ``(level, contact speed, duration, current at contact)`` of that
    flight. If even the limit arrives slower, the aim is half of what the
    limit gives (the limit itself if it does not reach the stop); 0 if the
    armature arrives faster without the coil.
    """
    imax = L[L_IMAX]
    vc = L[L_VPLAN]
    v, t, ic = flight(L, M, d, w, i, imax, t_switch)
    if v < 0.0:
        return imax, v, t, ic
    if v < vc:
        vc = 0.5 * v
    v0, t0, ic0 = flight(L, M, d, w, i, 0.0, t_switch)
    if v0 >= vc:
        return 0.0, v0, t0, ic0
    lo = 0.0
    hi = imax
    while hi - lo > 1e-3 * imax:
        mid = 0.5 * (lo + hi)
        vm, tm, icm = flight(L, M, d, w, i, mid, t_switch)
        if vm >= vc:
            hi, v, t, ic = mid, vm, tm, icm
        else:
            lo = mid
    return hi, v, t, ic


@nb.njit(cache=True)
def plan(L, M, d, w, i):
    """Rule 5: the plan ``(level, t_switch)`` from distance ``d``, speed ``w``, current ``i``.

    The coil is driven to ``level`` and, from ``t_switch`` on, to the
    tracking current (:func:`track_current`). A plan is admissible when it reaches the
    stop with at least the current ``i_bal`` that balances the springs there
    (the armature is not pulled off after contact). The switch times tried
    are ``N_SWITCH + 1`` points from now to the end of the flight without a
    switch, and no switch at all; each gets its level (:func:`plan_level`),
    and the admissible plan with the slowest contact wins (the latest on a
    tie). None admissible: the plan with the most current at contact.
    A fast approach can end with less current than a slow one (the motional
    voltage), so the admissible switch times need not be an interval.
    """
    horizon = L[L_T_PRED]
    level, v, t_free, ic = plan_level(L, M, d, w, i, horizon)
    best_level, best_t, best_v = level, horizon, v
    ok = ic >= L[L_IBAL] and v >= 0.0
    fb_level, fb_t, fb_i = level, horizon, ic if v >= 0.0 else -1.0
    for k in range(N_SWITCH, -1, -1):
        ts = t_free * k / N_SWITCH
        lv, vk, _, ick = plan_level(L, M, d, w, i, ts)
        if vk < 0.0:
            continue
        if ick >= L[L_IBAL]:
            if not ok or vk < best_v:
                best_level, best_t, best_v = lv, ts, vk
                ok = True
        elif not ok and ick > fb_i:
            fb_level, fb_t, fb_i = lv, ts, ick
    if ok:
        return best_level, best_t
    return fb_level, fb_t


@nb.njit(cache=True, inline="always")
def current_request(L, M, i, d_meas):
    """The signed force that the caller's inversion at the measured gap turns into ``i``."""
    g = L[L_GSTOP] + (d_meas if d_meas > 0.0 else 0.0)
    return L[L_DIR] * force_ig(M, i, g)


@nb.njit(cache=True, inline="always")
def compensated(L, xhat, vhat, u_now, friction):
    """Rule 6: ``(x, v)`` now from the estimates, their lags taken out."""
    a_prev = (u_now - L[L_K] * (xhat - L[L_X0]) - friction) / L[L_M]
    v_c = vhat + a_prev * L[L_TAU]
    return xhat + v_c * L[L_LEAD], v_c


@nb.njit(cache=True)
def bench_step(L, M, mode, xhat, vhat, i_catch, u_now, u_pump, friction):
    """Rule 5: one sample of the bench law; returns ``(mode, u_request)``.

    ``xhat, vhat``: the controller's estimates; ``i_catch``: the catching
    coil's measured current; ``u_now``: the net force of the measured
    currents (for the look-ahead of rule 6); ``u_pump``: what the key-on law
    asks now; ``friction``: model friction at ``vhat``. The planned current
    is returned as the force it gives at the measured gap, which the
    caller's inversion turns back into that current.
    """
    sigma = L[L_DIR]
    x_c, v_c = compensated(L, xhat, vhat, u_now, friction)
    d_meas = sigma * (L[L_XSTOP] - xhat)
    d = sigma * (L[L_XSTOP] - x_c)
    w = sigma * v_c
    dc = L[L_DCONTACT]
    d_p = d if d > 0.0 else 0.0
    if mode == MODE_HOLD:
        if d_meas > 4.0 * dc:
            mode = MODE_TRACK
        else:
            return mode, current_request(L, M, L[L_IHOLD], d_meas)
    if d_meas <= dc:
        return MODE_HOLD, current_request(L, M, L[L_IHOLD], d_meas)
    if mode == MODE_TRACK and w > 2.0 * L[L_VPLAN]:
        mode = MODE_PLAN  # still fast: the plan may choose again
    if mode == MODE_TRACK:
        # kept until held once slow: the current is on its way, and a bounce comes back
        # under it (under the holding current if tracking is not enough); given up only
        # when the armature moves away and neither brings it back
        if sigma * vhat >= 0.0 or w >= 0.0 or flight(L, M, d_p, w, i_catch, 0.0, 0.0)[0] >= 0.0:
            return mode, current_request(L, M, track_current(L, M, d_p, w), d_meas)
        if flight(L, M, d_p, w, i_catch, L[L_IHOLD], np.inf)[0] >= 0.0:
            return mode, current_request(L, M, L[L_IHOLD], d_meas)
        mode = MODE_APPROACH
    if mode == MODE_PLAN and sigma * vhat < 0.0 and w < 0.0:
        mode = MODE_APPROACH  # turned back before the stop: pump again
    if mode == MODE_APPROACH:
        if w > 0.0 and predict_contact(L, M, d_p, w, i_catch, L[L_IMAX]) >= 0.0:
            mode = MODE_PLAN
        else:
            return mode, u_pump
    i_p, t_switch = plan(L, M, d_p, w, i_catch)
    if t_switch < L[L_TS]:  # the switch falls before the next sample
        return MODE_TRACK, current_request(L, M, track_current(L, M, d_p, w), d_meas)
    return MODE_PLAN, current_request(L, M, i_p, d_meas)
