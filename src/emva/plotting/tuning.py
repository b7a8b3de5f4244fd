"""Tuning figure: key-on time and impact speed against the gain, per Imax."""

from __future__ import annotations

import numpy as np

from ._style import new_figure, save_figure


def plot_tuning(result, path=None):
    fig, ax = new_figure(1, 2, width=13, height=4.5)
    for n, interval in enumerate(result.intervals):
        color = f"C{n}"
        tk = result.t_k[interval.imax]
        ax[0].plot(result.gains, tk * 1e3, "-o", ms=2.5, color=color,
                   label=f"Imax = {interval.imax:g} A")
        ax[1].plot(result.gains, result.impact_speed[interval.imax], "-", color=color,
                   label=f"Imax = {interval.imax:g} A")
        if not interval.empty:
            ax[0].axvspan(interval.k_min, interval.k_max, color=color, alpha=0.08)
    if result.common is not None:
        for a in ax:
            a.axvspan(*result.common, color="k", alpha=0.12,
                      label=f"common [{result.common[0]:.2f}, {result.common[1]:.2f}] N")
    ax[0].axhline(result.t_max * 1e3, color="k", ls="--", lw=0.8, label="t_max")
    ax[0].axhline(result.t_n * 1e3, color="k", ls=":", lw=0.8, label="t_n")
    finite = np.concatenate([v[np.isfinite(v)] for v in result.t_k.values()] + [np.zeros(1)])
    ax[0].set(xlabel="K (N)", ylabel="key-on time t_k (ms)",
              ylim=(0, max(1.5 * result.t_max, finite.max()) * 1e3),
              title="key-on time (admissible bands shaded)")
    ax[1].axhline(result.speed_limit, color="k", ls="--", lw=0.8,
                  label=f"limit {result.speed_limit:.2f} m/s")
    ax[1].set(xlabel="K (N)", ylabel="steady impact speed (m/s)",
              title="uncaught closed loop: impact speed")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    return save_figure(fig, path)
