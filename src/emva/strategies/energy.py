"""Energy a key-on draws from the supply, up to the entry into Omega.

One function, :func:`keyon_supply_energy`. On the virtual bench it is the
supply energy the bench integrates from its coil states and switching
voltages (:mod:`emva.energy`: copper loss, the magnetic energy stored in the
coils and the mechanical work of the magnets). On the ideal loop, which has
no coils, it is an *estimate*: the copper loss ``R (i_u^2 + i_l^2)`` of the
currents of the force-to-current inversion, integrated over the key-on
phase; it leaves out the stored and the mechanical energy and so falls below
what a battery delivers (the copper loss dominates at these currents: 16 A
in 0.5 ohm dissipate 128 W, while the springs hold 0.5 J at the stop).
"""

from __future__ import annotations

import numpy as np

from ..magnet import coil_currents
from ..params import Params

__all__ = ["ENERGY_KIND", "keyon_supply_energy"]

#: what :func:`keyon_supply_energy` returns, for tables and JSON
ENERGY_KIND = ("supply energy on the bench (from the coil states and switching voltages); "
               "copper loss of the inverted currents on the ideal loop (estimate)")


def _integral(t: np.ndarray, y: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) if t.size > 1 else 0.0


def keyon_supply_energy(params: Params, traj, t_stop: float, *, plant=None) -> float:
    """Supply energy (J) of ``traj`` (ideal or bench trajectory) on ``[0, t_stop]``.

    Integrated on the trajectory's samples (trapezoids), so give it a run with
    dense samples over the key-on phase.
    """
    supplied = getattr(traj, "supply_energy", None)
    if supplied is not None:  # the bench: its integrated supply energy
        return float(np.interp(t_stop, traj.t, supplied) - supplied[0])
    keep = traj.t <= t_stop
    t = traj.t[keep]
    if hasattr(traj, "i_upper"):
        iu, il = traj.i_upper[keep], traj.i_lower[keep]
    else:
        law = (plant or traj._plant).law
        split = coil_currents(law, traj.u[keep], traj.x[keep], params["plant.xM"],
                              params["magnet.Imax"])
        iu, il = split.i_upper, split.i_lower
    return params["coil.R"] * _integral(t, iu * iu + il * il)
