"""Design-atlas figure: regions coloured in (p, K), landmark curves, the
admissible band shaded and the paper's +-20 % friction box."""

from __future__ import annotations

import numpy as np

from ._style import new_figure, save_figure

REGION_COLORS = {"I": "#d9d9d9", "II": "#c6dbef", "III": "#c7e9c0", "IV": "#fdd0a2",
                 "I+IV": "#fcbba1", "II+IV": "#dadaeb", "III+IV": "#fee391", "none": "#ffffff"}
_CURVE_STYLE = {"fold": ("k", "-"), "sliding": ("k", ":"), "hopf": ("tab:blue", "-"),
                "target_entry": ("tab:green", "--"), "tk_tmax": ("tab:green", "-"),
                "grazing": ("tab:red", "-"), "impact_energy": ("tab:red", "--")}


def plot_atlas(result, path=None):
    from ..bifurcation.atlas import regions_at

    fig, ax = new_figure(1, 1, width=11, height=6)
    o = result.options
    p_lo, p_hi = o.p_range
    from matplotlib.colors import ListedColormap

    names = sorted(REGION_COLORS)
    cmap = ListedColormap([REGION_COLORS[n] for n in names])
    shown: set[str] = set()
    if result.map is not None and len(result.map):
        # the brute-force cells, each a tile of the grid; unsettled cells marked x
        rows = result.map.rows
        ps = sorted({r["p"] for r in rows})
        ks = sorted({r["K"] for r in rows})
        idx = np.full((len(ks), len(ps)), np.nan)
        for r in rows:
            idx[ks.index(r["K"]), ps.index(r["p"])] = names.index(r["region"])
            shown.add(r["region"])
            if not r["settled"]:
                ax.plot(r["p"], r["K"], "x", color="k", ms=4, mew=0.8)
        ax.pcolormesh(ps, ks, idx, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5,
                      shading="nearest", rasterized=True)
        title = "design atlas over the brute-force map (codimension-two points: stars)"
    else:
        ps = np.linspace(p_lo, p_hi, 161)
        ks = np.linspace(o.kmin, o.kmax, 241)
        grid = [[regions_at(result, p, K) for p in ps] for K in ks]
        shown = {g for row in grid for g in row}
        idx = np.array([[names.index(g) for g in row] for row in grid])
        ax.pcolormesh(ps, ks, idx, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5,
                      shading="nearest", rasterized=True)
        title = "design atlas, regions from the curves (codimension-two points: stars)"
    for name, c in result.curves.items():
        color, ls = _CURVE_STYLE.get(name, ("k", "-"))
        ax.plot(c.p, c.K, ls, color=color, lw=1.4, label=name)
    band = [b for b in result.band if b["k_low"] is not None and b["k_high"] is not None]
    if band:
        ax.fill_between([b["p"] for b in band], [b["k_low"] for b in band],
                        [b["k_high"] for b in band], color="tab:purple", alpha=0.25,
                        label="admissible band")
    rg = result.robust_gain
    if rg is not None:
        ax.plot(rg["p_range"], [rg["K"]] * 2, "-", color="tab:purple", lw=3,
                label=f"robust gain {rg['K']:.2f} N")
    nominal = result.second.nominal
    if result.second.name == "friction.scale" and rg is not None:
        K = rg["design_gain"]["K"]
        ax.add_patch(__import__("matplotlib.patches", fromlist=["Rectangle"]).Rectangle(
            (0.8 * nominal, K - 0.5), 0.4 * nominal, 1.0, fill=False, ec="k", lw=1.2,
            ls="--", label=f"paper: K = {K:g} N, friction +-20 %"))
    ax.axvline(nominal, color="0.3", lw=0.6)
    for c2 in result.codim2:
        ax.plot(c2.p, c2.K, "*", color="k", ms=9)
    for name in names:
        if name in shown:
            ax.plot([], [], "s", color=REGION_COLORS[name], label=f"region {name}")
    ax.set(xlabel=result.second.label(), ylabel="K (N)", xlim=(p_lo, p_hi),
           ylim=(o.kmin, o.kmax), title=title)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return save_figure(fig, path)
