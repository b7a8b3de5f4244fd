"""The key-on strategies compared: robustness, detuning, time-energy front."""

from __future__ import annotations

import numpy as np

from ._style import new_figure, save_figure

_COLOURS = {"paper": "C0", "energy": "C1", "resonance": "C3", "bound": "k"}


def plot_strategies(result, path=None):
    fig, ax = new_figure(1, 3, width=15, height=4.6)
    mc = result.monte_carlo
    # (a) t_k distributions under the shared Monte Carlo
    for i, name in enumerate(mc.strategies):
        t = np.sort(np.where(mc.reached[i], mc.t_k[i], np.inf))
        y = np.arange(1, t.size + 1) / t.size
        fin = np.isfinite(t)
        ax[0].step(t[fin] * 1e3, y[fin], where="post", color=_COLOURS.get(name),
                   ls="--" if name == "energy" else "-", lw=2.2 if name == "paper" else 1.2,
                   label=f"{name} ({mc.success()[i]:.0%} meet the spec)")
    ax[0].axvline(result.t_max * 1e3, color="0.5", ls=":", lw=1, label="t_max")
    ax[0].set(xlabel="t_k (ms)", ylabel="fraction of samples entered", ylim=(0, 1.02),
              title=f"Monte Carlo, {mc.samples} samples ({mc.simulator})")
    # (b) detuning of the resonance strategy
    d = result.detuning
    tk = np.array([r.t_k if r.reached else np.nan for r in d.nominal])
    ax[1].plot(d.ratios, tk * 1e3, "o-", color="C3", label="t_k, nominal valve")
    ax[1].set(xlabel="f_drive / f_n", ylabel="t_k (ms)",
              title=f"resonance detuned (f_n = {result.natural_frequency:.1f} Hz)")
    if d.samples > 0:
        twin = ax[1].twinx()
        twin.plot(d.ratios, d.success * 100, "s--", color="0.3", ms=4,
                  label=f"success, {d.samples} samples")
        twin.set(ylabel="meet the spec (%)", ylim=(-3, 103))
        twin.legend(loc="upper right", fontsize=7)
    ax[1].legend(loc="upper left", fontsize=7)
    # (c) the time-energy front, ideal (filled) and bench (open)
    for name in ("paper", "energy", "resonance"):
        pts = [p for p in result.front if p.strategy == name]
        for sim, filled in (("ideal", True), ("bench", False)):
            runs = [getattr(p, sim) for p in pts]
            xs = [r.t_k * 1e3 for r in runs if r is not None and r.reached]
            ys = [r.energy for r in runs if r is not None and r.reached]
            ax[2].plot(xs, ys, "o-" if filled else "o--", color=_COLOURS[name],
                       mfc=_COLOURS[name] if filled else "none", lw=1 if filled else 0.7,
                       label=f"{name} ({sim})")
    bound = next(p for p in result.front if p.strategy == "bound")
    for run, ls in ((bound.ideal, "-"), (bound.bench, "--")):
        if run is not None and run.reached:
            ax[2].axvline(run.t_k * 1e3, color="k", ls=ls, lw=1.2,
                          label=f"bound ({run.simulator}) {run.t_k * 1e3:.1f} ms")
            ax[2].plot(run.t_k * 1e3, run.energy, "*", color="k", ms=10,
                       mfc="k" if run.simulator == "ideal" else "none")
    ax[2].set(xlabel="t_k (ms)", ylabel="supply energy to entry (J)",
              title="time-energy front (K, F_r swept)")
    for a in (ax[0], ax[2]):
        a.legend(fontsize=7)
    for a in ax:
        a.grid(alpha=0.3)
    return save_figure(fig, path)

