"""Fig. 19: the key-on manoeuvre (phase portrait with Omega, position, control)."""

from __future__ import annotations

import numpy as np

from ._style import MM, new_figure, save_figure


def plot_keyon(result, path=None):
    traj = result.trajectory
    if traj is None:
        raise ValueError("this key-on result was computed without keeping its trajectory")
    p = traj.params
    fig, ax = new_figure(1, 3, width=14, height=4.2)
    ax[0].plot(traj.x * MM, traj.v, lw=0.8, color="C0")
    if traj.target is not None:
        ox, ov = traj.target.outline()
        ax[0].fill(ox * MM, ov, color="C2", alpha=0.3, label=r"$\Omega$")
    if result.reached:
        ax[0].plot(result.x_k * MM, result.v_k, "r*", ms=10, label="entry")
    for stop in (p["plant.x_min"], p["plant.x_max"]):
        ax[0].axvline(stop * MM, color="k", lw=0.8, ls="--")
    ax[0].set(xlabel="x (mm)", ylabel="v (m/s)", title="phase portrait")
    ax[0].legend(loc="lower left")

    t_ms = traj.t * 1e3
    ax[1].plot(t_ms, traj.x * MM, lw=0.8)
    if result.reached:
        ax[1].axvline(result.t_k * 1e3, color="r", lw=0.8, label=f"t_k = {result.t_k*1e3:.1f} ms")
    ax[1].axvline(result.t_max * 1e3, color="k", lw=0.8, ls=":", label="t_max")
    ax[1].set(xlabel="t (ms)", ylabel="x (mm)", title="position")
    ax[1].legend(loc="lower right")

    lo, hi = traj.force_bounds()
    keyon_phase = traj.t <= (result.t_k if result.reached else np.inf)
    ax[2].plot(t_ms[keyon_phase], hi[keyon_phase], "k:", lw=0.8, label="bounds")
    ax[2].plot(t_ms[keyon_phase], lo[keyon_phase], "k:", lw=0.8)
    ax[2].plot(t_ms[keyon_phase], traj.u[keyon_phase], lw=0.8, label="u (saturated)")
    ax[2].set(xlabel="t (ms)", ylabel="u (N)", title="control force",
              ylim=(-3 * max(result.K, 1), 3 * max(result.K, 1)))
    ax[2].legend(loc="lower right")
    for a in ax:
        a.grid(alpha=0.3)
    verdict = "meets the specification" if result.spec_ok else "fails: " + "; ".join(
        result.spec_failures)
    chain = "virtual bench, " if hasattr(result, "sample_period") else ""
    fig.suptitle(f"key-on ({chain}{result.law} law), K = {result.K:g} N, "
                 f"Imax = {result.imax:g} A: {verdict}")
    return save_figure(fig, path)
