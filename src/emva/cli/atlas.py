"""``emva atlas``: every landmark continued in a second parameter."""

from __future__ import annotations

import numpy as np

from ..bifurcation.atlas import CURVES, AtlasOptions, design_atlas
from ..bifurcation.atlas_map import brute_force_map
from ..errors import EmvaInputError
from ._common import (
    PLOT_SUFFIXES,
    add_output_args,
    add_param_args,
    add_run_args,
    check_output_path,
    finite_float,
    params_from_args,
    positive_float,
    positive_int,
    print_json,
    runner_from_args,
    with_timings,
)


def register(sub) -> None:
    p = sub.add_parser(
        "atlas", help="landmarks continued in a second parameter, admissible band, robust gain",
        description="Continue each landmark (fold, sliding, Hopf, target entry, t_k = t_max, "
        "grazing, the impact-energy limit of `emva tune`) in a second parameter by a "
        "predictor-corrector in (K, p); report where landmarks are born or die and where "
        "they meet (codimension-two points), the admissible band [K_low(p), K_high(p)] and "
        "the gain admissible over the widest range of p about nominal. --map adds a "
        "brute-force K x p map classified by the simulator alone.")
    add_param_args(p)
    p.add_argument("--param", default="friction.scale", metavar="KEY",
                   help="second parameter: friction.scale (Fc, Fs, b together), magnet.Imax "
                   "or any numeric key such as friction.Fc, plant.k, impact.r")
    p.add_argument("--range", nargs=2, type=finite_float("--range"), default=(0.6, 1.4),
                   metavar=("LO", "HI"), help="range of the second parameter (default 0.6 1.4)")
    p.add_argument("--curves", nargs="+", choices=CURVES, metavar="NAME",
                   help=f"landmarks to continue (default all: {', '.join(CURVES)})")
    p.add_argument("--kmin", type=positive_float("--kmin"), default=0.0, metavar="N")
    p.add_argument("--kmax", type=positive_float("--kmax"), default=30.0, metavar="N")
    p.add_argument("--tol", type=positive_float("--tol"), default=1e-4, metavar="N",
                   help="width of each curve point's bracket (default 1e-4 N)")
    p.add_argument("--map", nargs=2, type=positive_int("--map"), metavar=("NK", "NP"),
                   help="also a brute-force map of NK gains x NP values of the parameter")
    p.add_argument("--out", metavar="FILE.parquet",
                   help="store of the map (resumable: finished cells are not recomputed)")
    add_run_args(p)
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)
    plot = check_output_path(args.plot, PLOT_SUFFIXES, "--plot")
    out = check_output_path(args.out, (".parquet",), "--out")
    if out is not None and args.map is None:
        raise EmvaInputError("--out stores the brute-force map: add --map NK NP")
    if args.kmax <= args.kmin:
        raise EmvaInputError(f"--kmax {args.kmax:g} must exceed --kmin {args.kmin:g}")
    lo, hi = args.range
    if lo >= hi:
        raise EmvaInputError(f"--range {lo:g} {hi:g}: expected the lower value first")
    opts = AtlasOptions((lo, hi), tuple(args.curves or CURVES), kmin=args.kmin,
                        kmax=args.kmax, tol=args.tol)
    with runner_from_args(args) as runner:
        result = design_atlas(params, args.param, opts, runner=runner)
        if args.map is not None:
            nk, n_p = args.map
            amap = brute_force_map(params, args.param, np.linspace(lo, hi, n_p),
                                   np.linspace(args.kmin, args.kmax, nk), store=out,
                                   runner=runner)
            result = result.with_map(amap)
    if plot is not None:
        result.plot(plot)
    if args.json:
        print_json(with_timings(result.to_dict(), runner))
        return 0
    d = result.to_dict()
    print(f"{result.second.label()} in [{lo:g}, {hi:g}] (nominal {result.second.nominal:g}); "
          f"at nominal: {result.scenario}")
    for name, pts in d["curves"].items():
        ends = d["curve_ends"][name]
        print(f"  {name:<14} {len(pts):3d} points, K {pts[0]['K']:.4f} N at p = "
              f"{pts[0]['p']:.4g} -> {pts[-1]['K']:.4f} N at p = {pts[-1]['p']:.4g}"
              + ("" if ends == ["range", "range"] else f"  (ends: {ends[0]}; {ends[1]})"))
    for name, why in d["absent"].items():
        print(f"  {name:<14} absent: {why}")
    for c in d["codim2"]:
        print(f"  codim-2: {c['kind']} at p = {c['p']:.4g}, K = {c['K']:.4f} N")
    rg = d["robust_gain"]
    if rg is None:
        needs = {"impact_energy"} | ({"target_entry", "tk_tmax"} & set(d["curves"]) or
                                     {"target_entry"})
        if not needs <= set(d["curves"]):
            print("  robust gain: needs the band's curves (target_entry or tk_tmax, and "
                  "impact_energy)")
        else:
            print("  robust gain: none (the band is empty at nominal)")
    else:
        print(f"  robust gain K = {rg['K']:.3f} N admissible for p in [{rg['p_range'][0]:.4g}, "
              f"{rg['p_range'][1]:.4g}]" + (f" (+-{100 * rg['tolerated_uncertainty']:.1f} %)"
                                            if "tolerated_uncertainty" in rg else "")
              + (" (at least: the range of p ends there)" if rg["limited_by_range"] else ""))
        dg = rg["design_gain"]

        def fmt(r):
            return "nowhere" if r is None else f"[{r[0]:.4g}, {r[1]:.4g}]"

        print(f"  control.K = {dg['K']:g} N: admissible for p in {fmt(dg['admissible'])}, "
              f"meets the specification for p in {fmt(dg['spec'])}")
        if result.second.name == "friction.scale":
            print("  paper: K = 22 N meets the specification with the friction parameters "
                  "+-20 % (p in [0.8, 1.2])")
    if result.map is not None:
        s = result.map.summary()
        print(f"  map: {s['cells']} cells ({s['computed']} computed, {s['reused']} from the "
              f"store, {s['settled']} settled): {s['regions']}")
    for path, what in ((out, "map store"), (plot, "figure")):
        if path is not None:
            print(f"{what}: {path}")
    return 0
