"""Fig. 14 (friction corners) and the Monte Carlo probability of meeting the spec."""

from __future__ import annotations

import numpy as np

from ._style import MM, new_figure, save_figure


def _stribeck(p, v):
    fc, fs, vs, d, b = (p[f"friction.{k}"] for k in ("Fc", "Fs", "vs", "delta", "b"))
    return np.sign(v) * (fc + (fs - fc) * np.exp(-np.abs(v / vs) ** d)) + b * v


def plot_corners(result, path=None):
    fig, ax = new_figure(1, 2, width=13, height=4.5)
    v = np.linspace(-0.3, 0.3, 1201)
    v = v[v != 0]
    for case in result.cases:
        nominal = case.label == "nominal"
        style = dict(color="k", lw=1.6, zorder=3) if nominal else dict(lw=0.6, alpha=0.6)
        ax[0].plot(v, _stribeck(case.params, v), label="nominal" if nominal else None, **style)
        traj = case.result.trajectory
        if traj is not None:
            keep = traj.t <= (case.result.t_k if case.result.reached else traj.t[-1])
            ax[1].plot(traj.t[keep] * 1e3, traj.x[keep] * MM,
                       label="nominal" if nominal else None, **style)
    p = result.cases[0].params
    lo = (p["target.x_open"] - p["target.rx"]) * MM
    ax[1].axhspan(lo, (p["target.x_open"] + p["target.rx"]) * MM, color="C2", alpha=0.2,
                  label=r"$\Omega_o$ positions")
    ax[1].axvline(p["target.t_max"] * 1e3, color="k", ls="--", lw=0.8, label="t_max")
    ax[0].set(xlabel="v (m/s)", ylabel="friction force (N)",
              title=f"friction, Fc Fs vs b at ±{result.rel:.0%} (16 corners)")
    worst = max(c.result.t_k for c in result.cases)
    ax[1].set(xlabel="t (ms)", ylabel="x (mm)",
              title=f"K = {result.K:g} N, Imax = {result.imax:g} A: "
              f"{'all meet the spec' if result.all_ok else 'some FAIL'}, "
              f"worst t_k = {worst * 1e3:.1f} ms")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="lower right")
    return save_figure(fig, path)


def plot_monte_carlo(result, path=None):
    fig, ax = new_figure(1, 1, width=7, height=4.5)
    lo, hi = result.band
    ax.fill_between(result.gains, lo, hi, color="C0", alpha=0.25, label="95 % (Wilson)")
    ax.plot(result.gains, result.probability, "-o", ms=3, color="C0", label="P(spec met)")
    ax.axvline(result.best_gain, color="k", ls="--", lw=0.8,
               label=f"best K = {result.best_gain:g} N")
    ax.set(xlabel="K (N)", ylabel="probability", ylim=(-0.02, 1.02),
           title=f"Monte Carlo, {result.ok.shape[0]} samples, seed {result.seed}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)
