"""The report's "Design atlas" section: every landmark in the friction scale."""

from __future__ import annotations

import numpy as np

from ..params import Params
from ._base import Figure, SectionOutput, Table


def compute_atlas(params: Params, settings: dict) -> SectionOutput:
    from ..bifurcation.atlas import AtlasOptions, design_atlas
    from ..bifurcation.atlas_map import brute_force_map

    lo, hi = settings["range"]
    result = design_atlas(params, "friction.scale",
                          AtlasOptions((lo, hi), steps=settings["steps"], tol=settings["tol"]))
    if settings["map"]:
        nk, n_p = settings["map"]
        result = result.with_map(brute_force_map(params, "friction.scale",
                                                 np.linspace(lo, hi, n_p),
                                                 np.linspace(0.0, 30.0, nk)))
    out = SectionOutput()
    out.figures.append(Figure("atlas_friction", "Design atlas in the friction scale (Fc, Fs, b "
                              "together): regions, landmark curves, admissible band and the "
                              "paper's +-20 % box", result.plot()))
    out.tables.append(Table(
        "atlas_curves", "Landmark curves: K at the ends of the range, and why each ends",
        ["landmark", "points", "p first", "K first (N)", "p last", "K last (N)", "ends"],
        [[n, len(c), c.points[0].p, c.points[0].K, c.points[-1].p, c.points[-1].K,
          "; ".join(c.ends)] for n, c in result.curves.items()]))
    out.tables.append(Table("atlas_codim2", "Codimension-two points", ["kind", "p", "K (N)"],
                            [[c.kind, c.p, c.K] for c in result.codim2]))
    rg = result.robust_gain
    if rg is not None:
        dg = rg["design_gain"]
        out.paragraphs.append(
            f"The gain admissible over the widest friction range about nominal is "
            f"K = {rg['K']:.2f} N, for friction scales {rg['p_range'][0]:.3g} to "
            f"{rg['p_range'][1]:.3g} (&plusmn;{100 * rg['tolerated_uncertainty']:.1f} %). The "
            f"paper's gain K = {dg['K']:g} N meets the specification for scales "
            f"{_range(dg['spec'])} (the paper: friction &plusmn;20 %), and stays below the "
            f"impact-energy limit of the tuning for {_range(dg['admissible'])}.")
        out.numbers.update({"atlas_robust_K": rg["K"],
                            "atlas_tolerated": rg["tolerated_uncertainty"]})
    return out


def _range(r) -> str:
    return "none" if r is None else f"{r[0]:.3g} to {r[1]:.3g}"
