"""Position, velocity and phase portrait of one simulated run."""

from __future__ import annotations

from ._style import MM, new_figure, save_figure


def plot_trajectory(traj, path=None):
    p = traj.params
    fig, ax = new_figure(1, 3, width=13, height=4)
    x_min, x_max = p["plant.x_min"] * MM, p["plant.x_max"] * MM
    ax[0].plot(traj.t * 1e3, traj.x * MM, lw=1)
    ax[0].set(xlabel="t (ms)", ylabel="x (mm)", title="position")
    ax[1].plot(traj.t * 1e3, traj.v, lw=1)
    ax[1].set(xlabel="t (ms)", ylabel="v (m/s)", title="velocity")
    ax[2].plot(traj.x * MM, traj.v, lw=1)
    ax[2].set(xlabel="x (mm)", ylabel="v (m/s)", title="phase portrait")
    for a, horizontal in ((ax[0], True), (ax[2], False)):
        for stop in (x_min, x_max):
            (a.axhline if horizontal else a.axvline)(stop, color="k", lw=0.8, ls="--")
    imp = traj.events.of_kind("impact")
    if len(imp):
        ax[2].plot(imp.x * MM, imp.v, "r.", ms=4, label="impacts")
        ax[2].legend(loc="upper left")
    if traj.target is not None:
        ox, ov = traj.target.outline()
        ax[2].plot(ox * MM, ov, "g-", lw=1)
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(f"K = {traj.control.K:g} N, status {traj.status}")
    return save_figure(fig, path)
