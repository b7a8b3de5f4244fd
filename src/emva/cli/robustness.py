"""``emva robustness corners|montecarlo``: the tuned gain under uncertainty."""

from __future__ import annotations

import sys

import numpy as np

from ..robustness import friction_corners, load_distributions, monte_carlo
from ._common import (
    PLOT_SUFFIXES,
    add_output_args,
    add_param_args,
    add_run_args,
    check_output_path,
    params_from_args,
    positive_float,
    positive_int,
    print_json,
    runner_from_args,
    with_timings,
)


def register(sub) -> None:
    p = sub.add_parser("robustness", help="friction corners (Fig. 14) or Monte Carlo")
    ps = p.add_subparsers(dest="mode", metavar="MODE")
    ps.required = True
    c = ps.add_parser("corners", help="Fc, Fs, vs, b varied together: 16 corners + nominal")
    add_param_args(c)
    c.add_argument("--K", type=positive_float("--K"), default=22.0, help="gain (N)")
    c.add_argument("--imax", type=positive_float("--imax"), help="current limit (A)")
    c.add_argument("--range", type=positive_float("--range"), default=0.2, dest="rel",
                   help="relative variation (default 0.2)")
    c.add_argument("--out", metavar="FILE.csv")
    add_run_args(c)
    add_output_args(c)
    c.set_defaults(func=run_corners)
    m = ps.add_parser("montecarlo", help="random parameter sets from a distribution file")
    m.add_argument("dist", metavar="DIST.toml", help="distribution file (see docs)")
    add_param_args(m)
    m.add_argument("--K", type=positive_float("--K"), nargs="+", help="gains (N)")
    m.add_argument("--kmin", type=positive_float("--kmin"), default=16.0)
    m.add_argument("--kmax", type=positive_float("--kmax"), default=26.0)
    m.add_argument("--dk", type=positive_float("--dk"), default=1.0)
    m.add_argument("--imax", type=positive_float("--imax"), help="current limit (A)")
    m.add_argument("--samples", type=int, help="number of samples (default: file, or 1000)")
    m.add_argument("--seed", type=int, help="random seed (default: file, or 0)")
    m.add_argument("--chunk", type=positive_int("--chunk"), default=50,
                   help="samples per task (default 50)")
    m.add_argument("--out", metavar="FILE", help="the probability table (.csv), or every "
                   "sample (.parquet: written chunk by chunk; a rerun with the same inputs "
                   "continues where an interrupted one stopped)")
    add_run_args(m)
    add_output_args(m)
    m.set_defaults(func=run_montecarlo)


def run_corners(args) -> int:
    params = params_from_args(args)
    plot = check_output_path(args.plot, PLOT_SUFFIXES, "--plot")
    out = check_output_path(args.out, (".csv",), "--out")
    with runner_from_args(args) as runner:
        result = friction_corners(params, args.K, imax=args.imax, rel=args.rel, runner=runner)
    if out is not None:
        result.to_csv(out)
    if plot is not None:
        result.plot(plot)
    if args.json:
        print_json(with_timings(result.to_dict(), runner))
        return 0
    print(f"K = {result.K:g} N, Imax = {result.imax:g} A, friction ±{result.rel:.0%}")
    print(f"{'case':>8} {'Fc':>6} {'Fs':>6} {'vs':>7} {'b':>6} {'t_k (ms)':>9} spec")
    for r in result.rows():
        print(f"{r['case']:>8} {r['Fc']:6.2f} {r['Fs']:6.2f} {r['vs']:7.4f} {r['b']:6.2f} "
              f"{r['t_k'] * 1e3:9.2f} {'ok' if r['spec_ok'] else 'FAIL'}")
    print("all cases meet the specification" if result.all_ok else "some cases FAIL")
    return 0


def run_montecarlo(args) -> int:
    params = params_from_args(args)
    if args.imax is not None:
        params = params.replace({"magnet.Imax": args.imax})
    plot = check_output_path(args.plot, PLOT_SUFFIXES, "--plot")
    out = check_output_path(args.out, (".csv", ".parquet"), "--out")
    dists, settings = load_distributions(args.dist, params)
    gains = args.K or list(np.arange(args.kmin, args.kmax + 0.5 * args.dk, args.dk))
    samples = args.samples or settings.get("samples", 1000)
    seed = args.seed if args.seed is not None else settings.get("seed", 0)
    store = out if out is not None and out.suffix.lower() == ".parquet" else None
    with runner_from_args(args) as runner:
        result = monte_carlo(params, dists, gains, samples=samples, seed=seed,
                             chunk=args.chunk, runner=runner, store=store)
    if result.settings.get("notice"):
        print(f"emva: {result.settings['notice']}", file=sys.stderr)
    if out is not None and store is None:
        result.to_csv(out)
    if plot is not None:
        result.plot(plot)
    if args.json:
        print_json(with_timings(result.to_dict(), runner))
        return 0
    lo, hi = result.band
    print(f"{result.ok.shape[0]} samples (seed {result.seed}, {result.rejected} redrawn)")
    print(f"{'K (N)':>7} {'P(spec)':>8} {'95 % band':>17}")
    for k, p, a, b in zip(result.gains, result.probability, lo, hi, strict=True):
        print(f"{k:7.2f} {p:8.3f}   [{a:.3f}, {b:.3f}]")
    print(f"best gain: {result.best_gain:g} N")
    if store is not None:
        print(f"samples: {store} ({result.settings['resumed']} of {result.ok.shape[0]} "
              "from an earlier run)")
    return 0
