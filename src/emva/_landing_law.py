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
5. The virtual bench (:func:`bench_step`, once per sample) adds three modes:
   ``APPROACH`` (the key-on law keeps pumping, the landing waits),
   ``TRACK`` (rule 3) and ``HOLD`` (rule 4). Every sample predicts the
   arrival speed ``w_arr`` under full effort: the full supply on the
   catching coil from its present current through its ``L(g)`` and ``R``,
   the force derated by ``alpha`` (:func:`predict_arrival`). The current
   rise time is inside that prediction. ``APPROACH -> TRACK`` when the
   armature moves towards the stop with ``0 <= w_arr <= v_engage``; in
   ``TRACK`` the request is the tracking force (never negative: the far
   coil does not brake); ``TRACK -> BOOST`` (full effort) whenever ``w_arr
   <= v_engage``, back when ``w_arr >= 2 v_engage``: the reserve that lets
   the coil catch up is spent, and the landing rides the full-effort
   boundary until it meets the reference, whatever the current lag.
   ``TRACK/BOOST -> HOLD``
   when the measured distance is within ``d_contact``; back to
   ``APPROACH`` when the armature moves away from the stop; ``HOLD -> TRACK``
   if it is knocked off by more than ``4 d_contact``.
6. The estimator's delay ``tau`` is compensated before the law: the state
   is predicted ``tau`` ahead with the model acceleration of the last
   request, ``x + v tau``, ``v + a tau``.
"""

import numba as nb

from ._force import force_ig

# -- parameter array ---------------------------------------------------------------
(L_M, L_K, L_X0, L_XSTOP, L_DIR, L_GSTOP, L_VC, L_LAM, L_KAPPA, L_FHOLD, L_TAU, L_DCONTACT,
 L_VENGAGE, L_ALPHA, L_FC, L_B, L_R, L_V, L_LS, L_LC, L_LG, L_IMAX, L_DT_PRED,
 L_T_PRED) = range(24)
L_SIZE = 24

MODE_APPROACH, MODE_TRACK, MODE_HOLD, MODE_BOOST = 0, 1, 2, 3
RISE, HELD, INSTANT = 0, 1, 2  # current during a prediction
FULL = 1e6  # a force request no coil meets: the caller's clip makes it full current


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


@nb.njit(cache=True)
def predict_arrival(L, M, d, w, i, current):
    """Speed at the stop under full effort on the catching coil, or -1 if it turns back.

    From distance ``d``, speed ``w`` and coil current ``i``: with ``current =
    RISE`` the current rises under the full supply through ``L(g)``, less the
    motional voltage of the closing gap, up to ``L_IMAX``; ``HELD`` keeps it
    at ``i``; ``INSTANT`` puts it at ``L_IMAX`` at once. The force is
    derated by ``alpha``; spring, Coulomb and
    viscous friction oppose. Explicit Euler at ``L_DT_PRED`` over at most
    ``L_T_PRED`` seconds (a screening prediction, not the simulation).
    """
    if w <= 0.0:
        return -1.0
    dt = L[L_DT_PRED]
    n = int(L[L_T_PRED] / dt) + 1
    s0 = L[L_DIR] * (L[L_XSTOP] - L[L_X0])  # spring stretch at the stop, towards it
    imax = L[L_IMAX]
    if current == INSTANT or i > imax:
        i = imax
    for _ in range(n):
        g = L[L_GSTOP] + d
        f = L[L_ALPHA] * force_ig(M, i, g)
        a = (f - L[L_K] * (s0 - d) - L[L_FC] - L[L_B] * w) / L[L_M]
        if current == RISE and i < imax:
            # L(g) di/dt = V - R i - i L'(g) dg/dt, and the gap closes at w: the motional
            # voltage i L_c w / (g + L_g0)^2 eats much of the supply at speed
            gl = g + L[L_LG]
            ind = L[L_LS] + L[L_LC] / gl
            i += dt * (L[L_V] - L[L_R] * i - i * L[L_LC] * w / (gl * gl)) / ind
            if i > imax:
                i = imax
        w_new = w + a * dt
        d -= 0.5 * (w + w_new) * dt
        w = w_new
        if d <= 0.0:
            return w if w > 0.0 else 0.0
        if w <= 0.0:
            return -1.0
    return -1.0


@nb.njit(cache=True)
def bench_step(L, M, mode, xhat, vhat, i_catch, u_now, u_pump, friction):
    """Rule 5: one sample of the bench law; returns ``(mode, u_request)``.

    ``xhat, vhat``: the controller's estimates; ``i_catch``: the catching
    coil's measured current; ``u_now``: the net force of the measured
    currents (for the look-ahead of rule 6); ``u_pump``: what
    the key-on law asks now; ``friction``: model friction at ``vhat``.
    """
    sigma = L[L_DIR]
    tau = L[L_TAU]
    # rule 6: the estimate lags by tau; look ahead with the model acceleration
    a_prev = (u_now - L[L_K] * (xhat - L[L_X0]) - friction) / L[L_M]
    x_c = xhat + vhat * tau
    v_c = vhat + a_prev * tau
    d_meas = sigma * (L[L_XSTOP] - xhat)
    d = sigma * (L[L_XSTOP] - x_c)
    w = sigma * v_c
    dc = L[L_DCONTACT]
    if mode == MODE_HOLD:
        if d_meas > 4.0 * dc:
            mode = MODE_TRACK
        else:
            return mode, hold_force(L)
    if d_meas <= dc:
        return MODE_HOLD, hold_force(L)
    if mode != MODE_APPROACH and sigma * vhat < 0.0 and w < 0.0:
        mode = MODE_APPROACH
    d_p = d if d > 0.0 else 0.0
    w_arr = predict_arrival(L, M, d_p, w, i_catch, RISE)
    if mode == MODE_APPROACH:
        if 0.0 <= w_arr <= L[L_VENGAGE]:
            mode = MODE_TRACK
        else:
            return mode, u_pump
    u = track_force(L, x_c, v_c, friction)
    # the reserve is used up: full effort, or the coil could not catch up later; full
    # effort lasts until the reserve is back twice over
    if w_arr <= L[L_VENGAGE] or (mode == MODE_BOOST and w_arr < 2.0 * L[L_VENGAGE]):
        return MODE_BOOST, sigma * FULL
    return MODE_TRACK, u

