"""Energy a key-on draws from the supply, up to the entry into Omega.

One function, :func:`keyon_supply_energy`, so that a finer accounting
replaces this one in one place. Today it is an *estimate*: the copper loss
``R (i_u^2 + i_l^2)`` integrated over the key-on phase, with the coil
currents of the run (the bench's simulated currents; on the ideal loop the
currents of the force-to-current inversion). It leaves out the magnetic
energy stored in the coils and the mechanical work of the magnets, and so
falls below what a battery delivers; the copper loss dominates at these
currents (e.g. 16 A in 0.5 ohm dissipate 128 W, while the springs hold
0.5 J at the stop).
"""

from __future__ import annotations

import numpy as np

from ..magnet import coil_currents
from ..params import Params

__all__ = ["ENERGY_KIND", "keyon_supply_energy"]

#: what :func:`keyon_supply_energy` returns, for tables and JSON
ENERGY_KIND = "copper loss of the coil currents (estimate)"


def _integral(t: np.ndarray, y: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) if t.size > 1 else 0.0


def keyon_supply_energy(params: Params, traj, t_stop: float, *, plant=None) -> float:
    """Supply energy (J) of ``traj`` (ideal or bench trajectory) on ``[0, t_stop]``.

    Integrated on the trajectory's samples (trapezoids), so give it a run with
    dense samples over the key-on phase.
    """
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
