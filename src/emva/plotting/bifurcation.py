"""Figures of the bifurcation analysis: the diagram (Fig. 7 style), Table III
panels, continued branches, sweeps and phase portraits (Figs. 8-13)."""

from __future__ import annotations

import numpy as np

from ._style import MM, new_figure, save_figure

__all__ = ["plot_bifurcation_diagram", "plot_branch", "plot_phase_portraits", "plot_study",
           "plot_sweep"]

_DIR_COLOR = {"forward": "tab:blue", "backward": "tab:orange"}


def _sweep_points(ax, table, *, label_prefix: str = "") -> None:
    for direction, color in _DIR_COLOR.items():
        sel = table.select(direction=direction)
        if not len(sel):
            continue
        moving = sel.kind != "rest"
        # tens of thousands of points: rasterised, so the SVG stays small
        ax.plot(sel.K[moving], sel.x[moving] * MM, "o", ms=2.2, color=color, mec="none",
                alpha=0.8, label=f"{label_prefix}{direction} sweep (Poincaré points)",
                rasterized=True)
        rest = ~moving
        if np.any(rest):
            ax.plot(sel.K[rest], sel.x[rest] * MM, "s", ms=2.2, color=color, mec="none",
                    alpha=0.8)


def _equilibria(ax, orbits) -> None:
    eqs = orbits.equilibria
    K = np.array([e.K for e in eqs])
    lo = np.array([e.lo for e in eqs])
    hi = np.array([e.hi for e in eqs])
    st = np.array([e.stable for e in eqs])
    step = max(1, len(eqs) // 60)
    idx = np.flatnonzero(st)[::step]
    ax.fill_between(K[st], lo[st] * MM, hi[st] * MM, color="0.6", alpha=0.35, lw=0)
    for arr in (lo, hi):
        ax.plot(K[idx], arr[idx] * MM, "x", color="k", ms=3.5, mew=0.8)
    ax.plot([], [], "x", color="k", ms=3.5, label="stable equilibrium set")
    un = ~st
    if np.any(un):
        ax.plot(K[un], np.array([e.unstable for e in eqs])[un] * MM, ":", color="k", lw=1.2,
                label="unstable equilibrium")


def _branch(ax, orbits, *, markers: bool = True) -> None:
    b = orbits.branch
    if b is None:
        return
    for i, j in b.segments():
        stable = bool(b.stable[i])
        for arr in (b.x, b.x_half):
            if stable:
                ax.plot(b.K[i:j], arr[i:j] * MM, "-", color="k", lw=1.3)
            else:
                ax.plot(b.K[i:j], arr[i:j] * MM, "o", mfc="white", mec="k", ms=3.5, mew=0.8)
    fold = orbits.landmarks.get("fold")
    if fold is not None and fold.K is not None and fold.x is not None:
        x0 = orbits.params.x0
        ax.plot([fold.K] * 2, [fold.x * MM, (2 * x0 - fold.x) * MM], "D", ms=3.5, color="k")
    ax.plot([], [], "-", color="k", lw=1.3, label="stable cycle (return map, continued)")
    ax.plot([], [], "o", mfc="white", mec="k", ms=3.5, label="unstable cycle (return map)")


def _separatrix(ax, orbits) -> None:
    sep = orbits.separatrix
    if sep is None or not len(sep):
        return
    cyc = sep.kind == "unstable cycle"
    edge = ~cyc
    for arr in (sep.x, sep.x_half):
        ax.plot(sep.K[cyc], arr[cyc] * MM, "o", mfc="white", mec="tab:red", ms=3.2, mew=0.8)
        ax.plot(sep.K[edge], arr[edge] * MM, "--", color="tab:red", lw=1.0)
    ax.plot([], [], "o", mfc="white", mec="tab:red", ms=3.2,
            label="separatrix: unstable cycle (P' > 1)")
    ax.plot([], [], "--", color="tab:red", lw=1.0,
            label="separatrix: edge of the equilibrium set")


def _describing(ax, orbits) -> None:
    df = orbits.describing
    x0 = orbits.params.x0
    for stable, ls in ((True, "-"), (False, "--")):
        m = df.curve_stable == stable
        k, X = df.curve_K[m], df.curve_X[m]
        keep = (k <= orbits.options.kmax) & (X <= orbits.params["plant.x_max"] - x0)
        for sign in (1, -1):
            ax.plot(k[keep], (x0 + sign * X[keep]) * MM, ls, color="tab:green", lw=0.9,
                    alpha=0.8)
    ax.plot([], [], "--", color="tab:green", lw=0.9, label="describing function (unstable)")
    ax.plot([], [], "-", color="tab:green", lw=0.9, label="describing function (stable)")


def _landmarks(ax, orbits, kmin: float, kmax: float, *, text: bool = True) -> None:
    lm = orbits.landmarks
    top = orbits.params["plant.x_max"] * MM
    for key in ("fold", "hopf", "grazing", "target_entry"):
        L = lm[key]
        if L.K is None or not kmin <= L.K <= kmax:
            continue
        ax.axvline(L.K, color="0.4", lw=0.7, ls=":")
        if text:
            ax.text(L.K, top + 0.12, f"{key.replace('_', ' ')}\n{L.K:.3f} N", ha="center",
                    va="bottom", fontsize=7)
    if text:
        for r in orbits.regions:
            lo, hi = max(r.interval[0], kmin), min(r.interval[1], kmax)
            if lo < hi:
                ax.text(0.5 * (lo + hi), orbits.params["plant.x_min"] * MM - 0.35, r.name,
                        ha="center", va="top", fontsize=10, weight="bold")


def _draw_diagram(ax, diagram, *, inset: bool = True, legend: bool = True) -> None:
    orbits = diagram.orbits
    p = diagram.params
    _equilibria(ax, orbits)
    _describing(ax, orbits)
    _sweep_points(ax, diagram.table)
    _branch(ax, orbits)
    _separatrix(ax, orbits)
    from ..target import TargetRegion

    target = TargetRegion.from_params(p)
    ax.axhline(target.x_threshold * MM, color="tab:purple", ls="--", lw=1.0,
               label=f"Ω threshold x = {target.x_threshold * MM:.2f} mm")
    for stop in (p["plant.x_min"], p["plant.x_max"]):
        ax.axhline(stop * MM, color="k", lw=0.6)
    opts = diagram.sweep_options or orbits.options
    kmin, kmax = opts.kmin, opts.kmax
    _landmarks(ax, orbits, kmin, kmax)
    ax.set(xlim=(kmin, kmax), ylim=(p["plant.x_min"] * MM - 0.9, p["plant.x_max"] * MM + 0.9),
           xlabel="K (N)", ylabel="x on the section (mm)",
           title=f"Closed-loop bifurcation diagram, Imax = {diagram.imax:g} A")
    fold = orbits.landmarks["fold"]
    if fold.K is not None and kmin <= fold.K <= kmax - 1.5:
        ax.annotate("backward-sweep points left of the fold are the slow\n"
                    "ghost of the vanished cycle: trust the return map there",
                    xy=(fold.K, p.x0 * MM), xytext=(fold.K + 1.0, p.x0 * MM + 1.3),
                    fontsize=7, arrowprops={"arrowstyle": "->", "lw": 0.6})
        if inset:
            _fold_inset(ax, diagram)
    ax.grid(alpha=0.25)
    if legend:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncols=4, fontsize=7,
                  frameon=False)


def _fold_inset(ax, diagram) -> None:
    orbits = diagram.orbits
    fold = orbits.landmarks["fold"]
    sliding = orbits.landmarks["sliding"]
    x0 = diagram.params.x0
    sub = ax.inset_axes([0.665, 0.29, 0.32, 0.33])
    k_lo, k_hi = fold.K - 0.06, fold.K + 0.09
    _equilibria(sub, orbits)
    _describing(sub, orbits)
    _sweep_points(sub, diagram.table)
    _branch(sub, orbits)
    _separatrix(sub, orbits)
    for key in ("fold", "sliding"):
        L = orbits.landmarks[key]
        if L.K is not None:
            sub.axvline(L.K, color="0.4", lw=0.7, ls=":")
            sub.text(L.K, (x0 + 1.45e-4) * MM, key, fontsize=6, ha="center", rotation=90)
    sub.set(xlim=(k_lo, k_hi), ylim=((x0 + 0.6e-4) * MM, (x0 + 1.6e-4) * MM))
    sub.tick_params(labelsize=6)
    title = "fold and sliding bifurcation"
    if sliding.K is not None and fold.K is not None:
        title += f" ({sliding.K - fold.K:.4f} N apart)"
    sub.set_title(title, fontsize=7)
    sub.grid(alpha=0.25)


def plot_bifurcation_diagram(diagram, path=None):
    """Fig. 7 for one current limit: sweeps, exact cycles, equilibria, separatrix,
    describing-function estimate, Ω threshold, landmarks and regions."""
    fig, ax = new_figure(width=12, height=7.8)
    _draw_diagram(ax, diagram)
    return save_figure(fig, path)


def plot_study(study, path=None):
    """One diagram panel per current limit (Table III)."""
    n = len(study.diagrams)
    if n == 1:
        return plot_bifurcation_diagram(study.diagrams[0], path)
    fig, axes = new_figure(n, 1, width=12, height=4.6 * n, squeeze=False)
    for i, (ax, d) in enumerate(zip(axes[:, 0], study.diagrams, strict=True)):
        _draw_diagram(ax, d, inset=False, legend=i == 0)
    return save_figure(fig, path)


def plot_sweep(sweep_result, path=None):
    """The Poincaré points of a sweep alone."""
    fig, ax = new_figure(width=10, height=5)
    _sweep_points(ax, sweep_result.table)
    ax.set(xlabel="K (N)", ylabel="x (mm)", title="Brute-force sweep")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.25)
    return save_figure(fig, path)


def plot_branch(branch, path=None):
    """A continued branch: position on the section and the multiplier."""
    fig, ax = new_figure(1, 2, width=11, height=4)
    for i, j in branch.segments():
        style = "-" if branch.stable[i] else "o"
        ax[0].plot(branch.K[i:j], branch.x[i:j] * MM, style, color="k", ms=3, mfc="white")
        ax[1].plot(branch.K[i:j], branch.multiplier[i:j], style, color="k", ms=3, mfc="white")
    ax[1].axhline(1.0, color="tab:red", lw=0.8, ls="--")
    ax[0].set(xlabel="K (N)", ylabel="x (mm)", title="cycles on the section")
    ax[1].set(xlabel="K (N)", ylabel="P'(x)", title="multiplier")
    for a in ax:
        a.grid(alpha=0.3)
    return save_figure(fig, path)


_ROLE_STYLE = {
    "trajectory": {"lw": 0.6, "alpha": 0.75},
    "stable cycle": {"lw": 2.0, "color": "k"},
    "unstable cycle": {"lw": 1.6, "color": "tab:red", "ls": "--"},
    "separatrix": {"lw": 1.6, "color": "tab:red", "ls": "--"},
}


def plot_phase_portraits(portraits, path=None):
    """One phase-plane panel per gain (Figs. 8-13)."""
    n = len(portraits)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = new_figure(rows, cols, width=4.6 * cols, height=3.9 * rows, squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for ax, pp in zip(axes.flat, portraits, strict=False):
        p = pp.params
        for o in pp.orbits:
            ax.plot(o.x * MM, o.v, rasterized=True, **_ROLE_STYLE.get(o.role, {}))
            if o.role == "trajectory":
                ax.plot(o.start[0] * MM, o.start[1], ".", color="0.3", ms=4)
        eq = pp.equilibrium
        if eq.stable:
            ax.plot([eq.lo * MM, eq.hi * MM], [0, 0], color="tab:blue", lw=4, solid_capstyle="butt",
                    label="equilibrium set")
        elif np.isfinite(eq.unstable):
            ax.plot(eq.unstable * MM, 0.0, "o", mfc="white", mec="tab:blue",
                    label="unstable equilibrium")
        for stop in (p["plant.x_min"], p["plant.x_max"]):
            ax.axvline(stop * MM, color="k", lw=0.8)
        for role in ("stable cycle", "unstable cycle", "separatrix"):
            if any(o.role == role for o in pp.orbits):
                ax.plot([], [], **_ROLE_STYLE[role], label=role)
        ax.set(xlabel="x (mm)", ylabel="v (m/s)", title=f"K = {pp.K:g} N")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper left")
        _portrait_zoom(ax, pp)
    return save_figure(fig, path)


def _portrait_zoom(ax, pp) -> None:
    """Near the fold everything happens within 0.2 mm of x0: add a zoom."""
    eq = pp.equilibrium
    small = [c for c in pp.cycles if abs(c.x - pp.params.x0) < 5e-4]
    if not (eq.stable and (small or eq.half_width > 0)):
        return
    if not small and pp.cycles:
        return
    x0 = pp.params.x0
    span = max([eq.half_width * 1.8] + [abs(c.x - x0) * 1.5 for c in small])
    sub = ax.inset_axes([0.6, 0.04, 0.38, 0.38])
    for o in pp.orbits:
        sub.plot(o.x * MM, o.v, rasterized=True, **_ROLE_STYLE.get(o.role, {}))
    sub.plot([eq.lo * MM, eq.hi * MM], [0, 0], color="tab:blue", lw=4, solid_capstyle="butt")
    vmax = 0.15 if not small else max(0.02, 1.2 * 816 * max(abs(c.x - x0) for c in small))
    sub.set(xlim=((x0 - span) * MM, (x0 + span) * MM), ylim=(-vmax, vmax))
    sub.tick_params(labelsize=6)
    sub.grid(alpha=0.3)
