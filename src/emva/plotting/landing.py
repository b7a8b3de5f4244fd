"""The last millimetre of a catch: phase portrait, position, both currents, supply power."""

from __future__ import annotations

import numpy as np

from ._style import MM, new_figure, save_figure


def plot_landing(traces, path=None):
    """One column of panels per :class:`~emva.landing.LandingTrace` in ``traces``."""
    traces = list(traces)
    fig, ax = new_figure(4, len(traces), width=5.5 * len(traces), height=11, squeeze=False)
    for j, tr in enumerate(traces):
        d_um = np.abs(tr.x_stop - tr.x) * 1e6
        t_ms = tr.t * 1e3
        head = f"{tr.kind} catch, {tr.chain}"
        ax[0][j].plot(d_um, np.abs(tr.v), lw=0.8)
        ax[0][j].set(xlabel="distance to the stop (um)", ylabel="|v| (m/s)", xscale="symlog",
                     title=f"{head}: phase portrait")
        ax[0][j].invert_xaxis()
        ax[1][j].plot(t_ms, tr.x * MM, lw=0.8)
        ax[1][j].axhline(tr.x_stop * MM, color="k", lw=0.8, ls="--")
        ax[1][j].set(xlabel="t (ms)", ylabel="x (mm)", title="position")
        ax[2][j].plot(t_ms, tr.i_catch, lw=0.8, label="catching coil")
        ax[2][j].plot(t_ms, tr.i_other, lw=0.8, label="far coil")
        ax[2][j].set(xlabel="t (ms)", ylabel="i (A)", title="coil currents")
        ax[2][j].legend(loc="best")
        ax[3][j].plot(t_ms, tr.p_supply, lw=0.6)
        ax[3][j].set(xlabel="t (ms)", ylabel="p (W)",
                     title="supply power" + (" (copper-loss estimate)" if tr.chain == "ideal"
                                             else ""))
    return save_figure(fig, path)
