"""Figures of identification and sensitivity: the paper's Figs. 2, 3 and 4.

* :func:`plot_identification` — Fig. 2: measured against identified model,
  (a) position in time, (b) phase portrait; with onset data also (c) the
  largest excursion of each onset run against its gain.
* :func:`plot_profiles` — profiles of J along each fitted parameter.
* :func:`plot_sensitivity` — Fig. 3 (index (6) against the change of each
  parameter) beside Fig. 4 (nominal and perturbed free responses).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

from ._style import MM, new_figure, save_figure

__all__ = ["plot_identification", "plot_profiles", "plot_sensitivity", "estimate_velocity"]


def estimate_velocity(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Velocity of sampled positions by a Savitzky-Golay derivative (about
    0.4 ms window), as a bench's derivative filter would give it."""
    dt = float(np.median(np.diff(t)))
    win = max(5, int(round(4e-4 / dt)) | 1)
    if win >= t.size:
        return np.gradient(x, t)
    return savgol_filter(x, win, 3, deriv=1, delta=dt)


def plot_identification(result, path=None):
    free, onset = result.free, result.onset
    ncols = (2 if free is not None else 0) + (1 if onset is not None else 0)
    fig, axes = new_figure(1, ncols, width=5.2 * ncols, height=4.2, squeeze=False)
    ax = list(axes[0])
    if free is not None:
        from ..identification.model import FreeExperiment

        exp = FreeExperiment(free)
        model = exp.simulate(result.params)
        m = free.fit_mask
        t, x = free.t[m], free.x[m]
        v = free.v[m] if free.v is not None else estimate_velocity(t, x)
        a, b = ax[0], ax[1]
        a.plot(t * 1e3, x * MM, "-", lw=1.4, color="0.25", label="data")
        a.plot(model.t * 1e3, model.x * MM, "--", lw=1.2, color="C3", label="model")
        a.set(xlabel="t (ms)", ylabel="x (mm)", title="(a) position")
        b.plot(x * MM, v, "-", lw=1.0, color="0.25",
               label="data" + ("" if free.v is not None else " (v by S-G derivative)"))
        b.plot(model.x * MM, model.v, "--", lw=1.0, color="C3", label="model")
        b.set(xlabel="x (mm)", ylabel="v (m/s)", title="(b) phase portrait")
        for axis in (a, b):
            axis.legend(loc="upper right", fontsize=8)
            axis.grid(alpha=0.3)
    if onset is not None:
        from ..identification.model import OnsetExperiment

        exp = OnsetExperiment(onset)
        c = ax[-1]
        data_amp, model_amp = [], []
        for run in onset.runs:
            mk = run.fit_mask
            data_amp.append(np.max(np.abs(run.x[mk] - run.x_rest)))
            tr = exp.simulate_run(result.params, run)
            model_amp.append(np.max(np.abs(tr.x - run.x_rest)) if tr.x.size else 0.0)
        K = onset.gains
        c.plot(K, np.array(data_amp) * MM, "o", ms=4, color="0.25", label="data")
        c.plot(K, np.array(model_amp) * MM, "x--", ms=5, lw=0.8, color="C3", label="model")
        fs = result.params["friction.Fs"]
        c.axvline(fs, color="C0", lw=0.8, ls=":", label=f"fitted Fs = {fs:.4g} N")
        c.set(xlabel="gain K (N)", ylabel="largest |x - x_rest| (mm)",
              title="(c) onset test")
        c.legend(loc="upper left", fontsize=8)
        c.grid(alpha=0.3)
    parts = ", ".join(f"{k} = {f.value:.4g}" + ("" if f.determined else " (?)")
                      for k, f in result.fitted.items())
    fig.suptitle(f"identified: {parts}; J = {result.J:.3g} m² s", fontsize=10)
    return save_figure(fig, path)


def plot_profiles(result, path=None):
    profs = result.profiles
    n = max(len(profs), 1)
    fig, axes = new_figure(1, n, width=3.6 * n, height=3.4, squeeze=False)
    for ax, pr in zip(axes[0], profs, strict=False):
        s2 = pr.threshold / 3.841458820694124
        ax.semilogy(pr.values, np.maximum((pr.J - pr.J_min) / s2, 1e-3), "o-", ms=3)
        ax.axhline(3.84, color="C3", lw=0.8, ls="--", label="95 % threshold")
        ax.axvspan(*pr.interval, color="C2", alpha=0.15, label="interval")
        short = pr.name.split(".", 1)[1]
        ax.set(xlabel=short, ylabel="(J - J_min) / s²", title=f"profile of J along {short}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return save_figure(fig, path)


def plot_sensitivity(result, path=None):
    tog = result.together
    ncols = 3 if tog is not None else 1
    fig, axes = new_figure(1, ncols, width=5.0 * ncols, height=4.0, squeeze=False)
    ax = axes[0]
    d = 100 * result.deltas
    for name in result.ranking:
        v = result.index[name]
        mask = v > 0
        ax[0].semilogy(d[mask], v[mask], "o-", ms=3, label=name.split(".", 1)[1])
    ax[0].set(xlabel="parameter change (%)", ylabel="index (6) (%)",
              title="Fig. 3: one parameter at a time")
    ax[0].grid(alpha=0.3, which="both")
    ax[0].legend(fontsize=8)
    if tog is not None:
        nominal = tog.responses[0]
        names = ", ".join(n.split(".", 1)[1] for n in tog.names)
        for k, (delta, resp, style) in enumerate(zip(tog.deltas, tog.responses[1:],
                                                     (":", "--"), strict=True)):
            a = ax[1 + k]
            a.plot(nominal.t * 1e3, nominal.x * MM, "-", lw=1.2, color="0.2", label="nominal")
            a.plot(resp.t * 1e3, resp.x * MM, style, lw=1.2, color="C3",
                   label=f"{100 * delta:+.0f} % ({tog.index[k]:.3g} %)")
            a.set(xlabel="t (ms)", ylabel="x (mm)",
                  title=f"Fig. 4({'ab'[k]}): {names} together")
            a.legend(fontsize=8, loc="upper right")
            a.grid(alpha=0.3)
    return save_figure(fig, path)
