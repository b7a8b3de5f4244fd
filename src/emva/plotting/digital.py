"""Fig. 15: the virtual-bench bifurcation diagram over the ideal one."""

from __future__ import annotations

from ._style import MM, new_figure, save_figure


def plot_diagram_comparison(ideal_table, comparison, path=None):
    """Ideal Poincaré points (grey) with the bench's forward and backward sweeps."""
    fig, ax = new_figure(1, 1, width=11, height=5)
    it = ideal_table.select(imax=comparison.imax) if len(ideal_table) else ideal_table
    ax.plot(it.K, it.x * MM, ".", ms=2, color="0.6", label="ideal (forward + backward)",
            rasterized=True)
    bench = comparison.table
    for direction, color in (("forward", "C2"), ("backward", "C3")):
        sel = bench.select(direction=direction)
        if len(sel):
            ax.plot(sel.K, sel.x * MM, "o", ms=3, mfc="none", color=color,
                    label=f"bench, {direction}", rasterized=True)
    shifts = ", ".join(f"{r['name']} {r['shift']:+.2f} N" for r in comparison.shifts
                       if r["shift"] == r["shift"])
    ax.set(xlabel="K (N)", ylabel="x on the section (mm)",
           title=f"ideal against virtual-bench diagram, Imax = {comparison.imax:g} A"
                 + (f"\nlandmark shifts: {shifts}" if shifts else ""))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)
