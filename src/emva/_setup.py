"""One validation and packing layer for every simulator entry point (private).

:func:`emva.simulate` and the virtual bench (:mod:`emva.digital.loop`) check
their run arguments and pack the slots the simulator core shares
(:mod:`emva._core`, rule 1) here, so both refuse the same inputs with the
same messages and fill the same slots the same way.
"""

from __future__ import annotations

import math

import numpy as np

from . import _layout as core
from .control import Catch, KeyOnLaw
from .errors import ParameterError
from .params import Params
from .target import TargetRegion

#: fastest initial speed accepted (m/s): far beyond any valve, finite for the step control
V_INIT_MAX = 100.0


def check_initial(params: Params, x_init: float | None, v_init: float) -> tuple[float, float]:
    """The initial state as floats (``x_init`` defaults to the spring's rest ``x0``)."""
    x = params.x0 if x_init is None else float(x_init)
    v = float(v_init)
    lo, hi = params["plant.x_min"], params["plant.x_max"]
    if not math.isfinite(x) or not lo <= x <= hi:
        raise ParameterError(
            f"x_init = {x:g} m lies outside the stroke [{lo:g}, {hi:g}] m "
            f"(positions are in metres, measured from the upper core)")
    if not math.isfinite(v) or abs(v) > V_INIT_MAX:
        raise ParameterError(f"v_init = {v:g} m/s: expected a finite speed below "
                             f"{V_INIT_MAX:g} m/s")
    return x, v


def check_t_end(t_end: float, t_start: float) -> float:
    t_end = float(t_end)
    if not (math.isfinite(t_end) and t_end >= t_start):
        raise ParameterError(f"t_end = {t_end:g} s: expected a finite time >= {t_start:g} s")
    return t_end


def sample_times(t_eval: np.ndarray | int | None, t_start: float, t_end: float) -> np.ndarray:
    """The sample instants: none, ``n`` uniform ones, or the given sorted times in the span."""
    if t_eval is None:
        return np.zeros(0)
    if isinstance(t_eval, int | np.integer):
        if t_eval < 0:
            raise ParameterError(f"t_eval = {int(t_eval)}: expected a number of samples >= 0")
        return np.linspace(t_start, t_end, int(t_eval))
    t_out = np.atleast_1d(np.asarray(t_eval, dtype=float))
    if t_out.ndim != 1:
        raise ParameterError("t_eval: expected a one-dimensional array of sample times")
    if not np.all(np.isfinite(t_out)):
        raise ParameterError("t_eval: sample times must be finite numbers")
    if t_out.size and np.any(np.diff(t_out) < 0):
        raise ParameterError("t_eval: sample times must be sorted")
    if t_out.size and (t_out[0] < t_start or t_out[-1] > t_end):
        raise ParameterError(
            f"t_eval: sample times must lie in [t_start, t_end] = [{t_start:g}, {t_end:g}] s")
    return t_out


def resolve_target(params: Params, target: TargetRegion | None,
                   catch: Catch | None) -> TargetRegion | None:
    """The target region of a run: the given one, or the catch's stop's region."""
    if catch is not None and target is None:
        return TargetRegion.from_params(params, catch.stop)
    return target


def energy_level(params: Params, stop: str) -> float:
    """``E*``: the spring energy at the stop the key-on aims for (eq. (9))."""
    x_stop = params["plant.x_max"] if stop == "open" else params["plant.x_min"]
    return 0.5 * params["plant.k"] * (x_stop - params.x0) ** 2


def pack_control(params: Params, control: KeyOnLaw, *, eps: float, stop: str,
                 catch: Catch | None, size: int) -> np.ndarray:
    """The control slots every plant reads (core rule 1), in an array of ``size``."""
    c = np.zeros(size)
    c[core.C_LAW] = core.LAW_CODES[control.law]
    c[core.C_K] = control.K
    c[core.C_EPS] = eps
    c[core.C_ESTAR] = energy_level(params, stop)
    kick = control.kickoff
    if kick is not None and kick.duration > 0:
        c[core.C_KICK_T] = kick.duration
        c[core.C_KICK_F] = kick.force
        c[core.C_KICK_DIR] = 1.0 if kick.direction == "open" else -1.0
        c[core.C_KICK_N] = kick.pulses
    # strategy hook: slots a law of emva.strategies sets itself, by layout name
    for name, value in getattr(control, "kernel_slots", dict)().items():
        c[getattr(core, "C_" + name)] = value
    if catch is not None:
        c[core.C_CATCH] = core.CATCH_FEEDFORWARD
        c[core.C_CATCH_DIR] = 1.0 if catch.stop == "open" else -1.0
    return c


def pack_target(target: TargetRegion | None, terminal: bool) -> np.ndarray:
    t = np.zeros(core.T_SIZE)
    if target is not None:
        t[core.T_ON] = 1.0
        t[core.T_XC], t[core.T_RX], t[core.T_RV] = target.xc, target.rx, target.rv
        t[core.T_TERMINAL] = 1.0 if terminal else 0.0
    return t


def event_buffers(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Empty event buffers ``(t, kind, x, v)`` for ``m`` events."""
    return np.zeros(m), np.zeros(m, dtype=np.int64), np.zeros(m), np.zeros(m)


def info_array(size: int) -> np.ndarray:
    """The kernel's info array; the instants that may never come start as NaN."""
    info = np.zeros(size)
    info[[core.I_TK, core.I_XK, core.I_VK]] = np.nan
    return info
