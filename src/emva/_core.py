"""The event-driven simulator core shared by every plant (private).

A plant kernel (:mod:`emva._kernel` for the ideal loop, :mod:`emva.digital._kernel`
for the virtual bench) is a loop over this core. The contract, in numbered rules:

1. **Layouts** (:mod:`emva._layout`, importable without Numba). Both kernels
   read the same slots: ``P_*`` (plant), ``T_*``
   (target ellipse), ``O_*`` (options, one list :data:`OPTION_FIELDS`),
   the first :data:`C_CORE_SIZE` control slots ``C_*`` and the first
   :data:`I_CORE_SIZE` info slots ``I_*``; a plant appends its own slots
   after those. Statuses ``ST_*`` and event kinds ``EV_*`` are one table
   (:data:`STATUS_NAMES`, :data:`EVENT_NAMES`).
2. **State and stages.** The continuous state is a set of components
   (``x, v`` first). A plant evaluates its right-hand side at the stage
   arguments :func:`dp_arg` gives, component by component (reverse
   communication: the core never calls the plant, so every function here is
   inlined into the plant's kernel and Numba's disk cache holds).
3. **Step control.** :func:`dp_err_sq` per integrated component,
   :func:`dp_err_norm` over them; :func:`step_control` accepts a step when the
   norm is at most 1 and gives the next size (:func:`step_grow`) or the retry's
   (:func:`step_shrink`). :func:`clamp_step` ends a step on the next time
   event (the plant's: kick-off boundaries, sample instants, drive edges,
   ``t_end``); :func:`step_status` ends the run when the step size has
   collapsed or the step budget is spent.
4. **Events.** After an accepted step the plant evaluates its event
   functions at the step end (positive while nothing happens). A sign change
   is located on the dense output (:func:`dp_dense_coef`,
   :func:`dense_eval`) by the Illinois method (:func:`illinois_guess`,
   :func:`illinois_update`) to ``event_tol`` seconds. The shared event
   functions are :func:`turn_value`, :func:`stop_gap` and
   :func:`target_level` (a step that passes near the ellipse,
   :func:`target_near`, is also checked at three interior points). An impact
   whose stop is passed and re-crossed inside one step is bracketed by the
   turning point beyond the stop (:func:`impact_bracket`), so turning points
   are located first; :func:`earliest` keeps the first event of the step.
5. **Redone step.** The step is redone to the event instant so the event
   state has the 5th-order accuracy; for an impact :func:`landing_dt` gives
   the Newton correction of the step size that lands ``x`` on the stop.
6. **Accumulations.** After an impact ``v -> -r v`` that the Filippov rule on
   the stop holds (the force pulling away, with the control on its branch
   away from the stop, i.e. its worst case, does not exceed ``Fs``), the rest
   of the accumulation is summed in closed form and the armature rests on
   the stop: when the rebound is slower than ``zeno_v`` by :func:`zeno_time`
   (the geometric series ``2 v / (a (1 - r))`` under the acceleration ``a``
   into the stop), and for any ``r < 1`` as soon as three successive impacts
   on the stop, with only turning points between them, show one geometric
   series (:func:`accumulation_time`; this covers friction and a control
   that switches with the sign of ``v`` at every rebound).
7. **Buffers.** :func:`log_event` appends to the event buffer (it never
   overflows: a full buffer is the plant's ``ST_MAX_EVENTS``);
   :func:`fill_samples` writes the state columns of the samples of a step
   from its dense output, the plant then writes its own columns (the force
   first, then any integrated quantity) for the rows it returns;
   :func:`write_info` fills the core's info slots at the end.

Adding to a plant: a control law is one function of the plant (its force
or current request, called where the plant evaluates its right-hand side
or runs its controller) and, if it switches, one event function; an extra
integrated quantity (energy drawn from the supply, say) is one more state
component with its derivative in the right-hand side, its absolute
tolerance in the error norm, and an output column.
"""

import math

import numba as nb
import numpy as np

from ._layout import (
    EV_IMPACT,
    EV_TURN,
    I_NEVENTS,
    I_NOUT,
    I_NREJECT,
    I_NRHS,
    I_NSTEPS,
    I_T,
    I_V,
    I_X,
    P_XMAX,
    P_XMIN,
    ST_MAX_STEPS,
    ST_RUNNING,
    ST_UNDERFLOW,
    T_RV,
    T_RX,
    T_XC,
)

# -- Dormand-Prince 5(4) tableau and dense output (Hairer; as in scipy RK45) -----------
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
N_STAGES = 7  # with the first-same-as-last stage


@nb.njit(cache=True, inline="always")
def dp_arg(st, y0, h, k1, k2, k3, k4, k5, k6):
    """Argument of stage ``st + 1`` (st = 1..5) of one component; st = 6: the 5th-order result."""
    if st == 1:
        return y0 + h * A21 * k1
    if st == 2:
        return y0 + h * (A31 * k1 + A32 * k2)
    if st == 3:
        return y0 + h * (A41 * k1 + A42 * k2 + A43 * k3)
    if st == 4:
        return y0 + h * (A51 * k1 + A52 * k2 + A53 * k3 + A54 * k4)
    if st == 5:
        return y0 + h * (A61 * k1 + A62 * k2 + A63 * k3 + A64 * k4 + A65 * k5)
    return y0 + h * (B1 * k1 + B3 * k3 + B4 * k4 + B5 * k5 + B6 * k6)


@nb.njit(cache=True, inline="always")
def dp_err_sq(h, y0, y1, k1, k3, k4, k5, k6, k7, atol, rtol):
    """Squared scaled error estimate of one component."""
    e = h * (E1 * k1 + E3 * k3 + E4 * k4 + E5 * k5 + E6 * k6 + E7 * k7)
    sc = atol + rtol * max(abs(y0), abs(y1))
    return (e / sc) ** 2


@nb.njit(cache=True, inline="always")
def dp_err_norm(sum_sq, n):
    """RMS norm of the scaled errors of ``n`` components."""
    return math.sqrt(sum_sq / n)


@nb.njit(cache=True, inline="always")
def step_grow(h, err):
    """Next step size after an accepted step."""
    return h * (10.0 if err == 0.0 else min(10.0, 0.9 * err ** -0.2))


@nb.njit(cache=True, inline="always")
def step_shrink(h, err):
    """Step size to retry after a rejected step (NaN error: a tenth)."""
    if err != err:
        return h * 0.1
    return h * max(0.2, 0.9 * err ** -0.2)


@nb.njit(cache=True, inline="always")
def step_control(h, err, n_steps, n_rej):
    """``(h_next, accepted, n_steps, n_rej)``: accepted when the error norm is at most 1;
    ``h_next`` is the size of the next step (grown) or of the retry (shrunk)."""
    if err <= 1.0:
        return step_grow(h, err), True, n_steps + 1, n_rej
    return step_shrink(h, err), False, n_steps, n_rej + 1


@nb.njit(cache=True, inline="always")
def step_status(t, h, last, n_steps, n_rej, max_steps):
    """``ST_UNDERFLOW`` or ``ST_MAX_STEPS`` when the next step may not be taken."""
    if step_underflow(t, h, last):
        return ST_UNDERFLOW
    if n_steps + n_rej >= max_steps:
        return ST_MAX_STEPS
    return ST_RUNNING


@nb.njit(cache=True, inline="always")
def clamp_step(t, h, h_max, t_next):
    """``(h, last)``: the step bounded by ``h_max`` and ending on the time event ``t_next``.

    A step that would stop short of the event by less than the underflow threshold ends
    on it: the remainder would be a step of a few ulps whose successor underflows.
    """
    if h > h_max:
        h = h_max
    if t + h >= t_next - 1e-15 * max(1.0, abs(t)):
        return t_next - t, True
    return h, False


@nb.njit(cache=True, inline="always")
def step_underflow(t, h, last):
    return h < 1e-15 * max(1.0, abs(t)) and not last


@nb.njit(cache=True, inline="always")
def dp_dense_coef(j, k1, k3, k4, k5, k6, k7):
    """Coefficient ``j`` (0..3) of the dense-output polynomial of one component."""
    return (k1 * DP[0, j] + k3 * DP[2, j] + k4 * DP[3, j] + k5 * DP[4, j] + k6 * DP[5, j]
            + k7 * DP[6, j])


@nb.njit(cache=True, inline="always")
def dense_eval(y0, h, q, c, theta):
    """Component ``c`` at ``theta`` in [0, 1] of a step from its coefficients ``q[c]``."""
    t2 = theta * theta
    t3 = t2 * theta
    t4 = t3 * theta
    return y0 + h * (q[c, 0] * theta + q[c, 1] * t2 + q[c, 2] * t3 + q[c, 3] * t4)


# -- event location ----------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def illinois_guess(a, b, fa, fb):
    """Next point of the Illinois method on the bracket [a, b] (fa > 0 >= fb)."""
    c = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
    if not (a < c < b):
        c = 0.5 * (a + b)
    return c


@nb.njit(cache=True, inline="always")
def illinois_update(a, b, fa, fb, keep, c, fc):
    """``(a, b, fa, fb, keep)`` after the value ``fc`` at ``c``; ``keep`` halves a stale end."""
    if fc > 0.0:
        if keep == -1:
            fb *= 0.5
        return c, b, fc, fb, -1
    if keep == 1:
        fa *= 0.5
    return a, c, fa, fc, 1


@nb.njit(cache=True, inline="always")
def earliest(best_theta, best, theta, e):
    """The earliest event of a step so far: ``(theta, e)`` when it precedes ``best``."""
    if theta < best_theta:
        return theta, e
    return best_theta, best


@nb.njit(cache=True, inline="always")
def turn_value(s, v):
    """Positive while moving in the direction ``s``."""
    return s * v


@nb.njit(cache=True, inline="always")
def stop_gap(P, s, x):
    """Distance to the stop ahead (direction ``s``); the impact is its zero."""
    return P[P_XMAX] - x if s > 0 else x - P[P_XMIN]


@nb.njit(cache=True, inline="always")
def target_level(T, x, v):
    """Negative inside the target ellipse."""
    a = (x - T[T_XC]) / T[T_RX]
    b = v / T[T_RV]
    return a * a + b * b - 1.0


@nb.njit(cache=True, inline="always")
def target_near(T, x0, x1, v0, v1, h):
    """Whether the step [x0, x1] may graze the target ellipse in between (then three
    interior points of the dense output are checked as well)."""
    return abs(0.5 * (x0 + x1) - T[T_XC]) < T[T_RX] + 0.5 * h * (abs(v0) + abs(v1))


@nb.njit(cache=True, inline="always")
def impact_bracket(P, s, x_turn, theta_turn):
    """Upper end of the impact bracket: the turning point inside the step when it lies
    beyond the stop (the stop was passed and re-crossed), otherwise -1."""
    if theta_turn > 0.0 and stop_gap(P, s, x_turn) <= 0.0:
        return theta_turn
    return -1.0


@nb.njit(cache=True, inline="always")
def landing_dt(P, s, x_ev, v_ev, h_ev, h):
    """Newton correction of the redone step's size that lands ``x`` on the stop; 0 when
    converged or not applicable (the caller stops iterating then)."""
    if v_ev == 0.0:
        return 0.0
    dt = -((x_ev - P[P_XMAX]) if s > 0 else (x_ev - P[P_XMIN])) / v_ev
    if abs(dt) <= 1e-16 or not (0.0 < h_ev + dt < 1.5 * h):
        return 0.0
    return dt


@nb.njit(cache=True, inline="always")
def zeno_time(v, a, r):
    """Remaining time of an accumulation of impacts starting with rebound speed ``|v|``
    under a constant acceleration ``a`` into the stop: ``2 |v| / (a (1 - r))``."""
    if r >= 1.0 or v == 0.0 or not (a > 0.0):
        return 0.0
    return 2.0 * abs(v) / (a * (1.0 - r))


#: relative agreement of two successive rebound cycles (speed ratio and time ratio) that
#: marks an accumulation of impacts under a constant force: the flights then scale
#: exactly by the speed ratio, so the rest of the series is summed (rule 6)
ACCUMULATION_TOL = 1e-4


@nb.njit(cache=True, inline="always")
def accumulation_time(t1, v1, t2, v2, t3, v3):
    """Remaining time of an accumulation seen in three successive impacts on one stop at
    ``t1 < t2 < t3`` with incoming speeds ``v1, v2, v3`` (only turning points between
    them), or -1 when they are not one geometric series.

    Under piecewise constant forces (the force into the stop, Coulomb friction, a control
    that switches with the sign of ``v``) every flight is the previous one scaled by the
    speed ratio ``rho = |v3 / v2|``: the two ratios ``|v2 / v1|``, ``|v3 / v2|`` and the
    flight-time ratio ``(t3 - t2) / (t2 - t1)`` agree, and the flights still to come sum
    to ``(t3 - t2) rho / (1 - rho)``. Without friction ``rho = r`` and this is
    ``2 v / (a (1 - r))`` with ``v = r |v3|`` the rebound speed and ``a`` the
    acceleration into the stop."""
    if v1 == 0.0 or v2 == 0.0 or not (t1 < t2 < t3):
        return -1.0
    rho1 = abs(v2 / v1)
    rho = abs(v3 / v2)
    if not (rho < 1.0) or rho1 >= 1.0:
        return -1.0
    tau = (t3 - t2) / (t2 - t1)
    if abs(rho / rho1 - 1.0) > ACCUMULATION_TOL or abs(tau / rho - 1.0) > ACCUMULATION_TOL:
        return -1.0
    return (t3 - t2) * rho / (1.0 - rho)


@nb.njit(cache=True, inline="always")
def accumulation_from_log(ev_t, ev_kind, ev_x, ev_v, n, t, x, v_in):
    """:func:`accumulation_time` of the impact at ``(t, x)`` with incoming speed ``v_in``
    and the two before it in the event buffer (its first ``n`` entries, the present
    impact not among them), when the last four entries are impact, turn, impact, turn
    on the same stop; otherwise -1."""
    if n < 4:
        return -1.0
    if not (ev_kind[n - 1] == EV_TURN and ev_kind[n - 2] == EV_IMPACT
            and ev_kind[n - 3] == EV_TURN and ev_kind[n - 4] == EV_IMPACT):
        return -1.0
    if ev_x[n - 2] != x or ev_x[n - 4] != x:
        return -1.0
    return accumulation_time(ev_t[n - 4], ev_v[n - 4], ev_t[n - 2], ev_v[n - 2], t, v_in)


# -- buffers -------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def log_event(ev_t, ev_kind, ev_x, ev_v, n, t, kind, x, v):
    """Append an event; returns the new count (unchanged when the buffer is full)."""
    if n < ev_t.size:
        ev_t[n] = t
        ev_kind[n] = kind
        ev_x[n] = x
        ev_v[n] = v
        return n + 1
    return n


@nb.njit(cache=True, inline="always")
def fill_samples(t_out, out, i_out, t, t_hi, h, y, q, n):
    """State columns ``0..n-1`` of the samples in ``(.., t_hi]`` of the step ``[t, t + h]``
    from its dense output (``h = 0``: the state ``y`` held); returns the next row."""
    while i_out < t_out.size and t_out[i_out] <= t_hi:
        for c in range(n):
            if h > 0.0:
                out[i_out, c] = dense_eval(y[c], h, q, c, (t_out[i_out] - t) / h)
            else:
                out[i_out, c] = y[c]
        i_out += 1
    return i_out


@nb.njit(cache=True, inline="always")
def write_info(info, n_ev, n_steps, n_rej, n_rhs, i_out, t, x, v):
    """The core's info slots at the end of a run."""
    info[I_NEVENTS] = n_ev
    info[I_NSTEPS] = n_steps
    info[I_NREJECT] = n_rej
    info[I_NRHS] = n_rhs
    info[I_NOUT] = i_out
    info[I_T] = t
    info[I_X] = x
    info[I_V] = v
