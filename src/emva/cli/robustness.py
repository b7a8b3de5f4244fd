"""``emva robustness corners|montecarlo``: the tuned gain under uncertainty."""

from __future__ import annotations

import sys

import numpy as np

from .._files import atomic_output
from ..errors import EmvaInputError
from ..robustness import friction_corners, load_distributions, monte_carlo
from ._common import (
    CURRENT,
    FRACTION,
    GAIN,
    SEED,
    add_output_args,
    add_param_args,
    add_run_args,
    params_from_args,
    print_json,
    runner_from_args,
    with_timings,
)
from ._types import AtMost, Count, InputFile, Number, OutputFile, grid_size, refuse_together

# A Monte Carlo run keeps every sample's outcome per gain: bounded to stay in memory.
MAX_SAMPLES = 1_000_000


def register(sub) -> None:
    p = sub.add_parser("robustness", help="friction corners (Fig. 14) or Monte Carlo")
    ps = p.add_subparsers(dest="mode", metavar="MODE")
    ps.required = True
    c = ps.add_parser("corners", help="Fc, Fs, vs, b varied together: 16 corners + nominal")
    add_param_args(c)
    c.add_argument("--K", type=GAIN, default=22.0, metavar="N", help="gain (N)")
    c.add_argument("--imax", type=CURRENT, metavar="A", help="current limit (A)")
    c.add_argument("--range", type=FRACTION, default=0.2, dest="rel",
                   help="relative variation (default 0.2)")
    c.add_argument("--out", metavar="FILE.csv", type=OutputFile((".csv",)),
                   help="write the corner table as CSV")
    add_run_args(c)
    add_output_args(c)
    c.set_defaults(func=run_corners)
    m = ps.add_parser("montecarlo", help="random parameter sets from a distribution file")
    m.add_argument("dist", metavar="DIST.toml", type=InputFile("a distribution file"),
                   help="distribution file (see docs)")
    add_param_args(m)
    m.add_argument("--K", type=GAIN, nargs="+", metavar="N", action=AtMost,
                   max_items=1000, help="gains (N), at most 1000; or a grid:")
    m.add_argument("--kmin", type=GAIN, metavar="N", help="grid start (default 16 N)")
    m.add_argument("--kmax", type=GAIN, metavar="N", help="grid end (default 26 N)")
    m.add_argument("--dk", type=Number("N", 0.0, 100.0, lo_open=True), metavar="N",
                   help="grid step (default 1 N; at most 1000 gains)")
    m.add_argument("--imax", type=CURRENT, metavar="A", help="current limit (A)")
    m.add_argument("--samples", type=Count(1, MAX_SAMPLES, "samples"),
                   help=f"number of samples (default: file, or 1000; at most {MAX_SAMPLES})")
    m.add_argument("--seed", type=SEED, help="random seed (default: file, or 0)")
    m.add_argument("--chunk", type=Count(1, MAX_SAMPLES, "samples"), default=50,
                   help="samples per task (default 50)")
    m.add_argument("--out", metavar="FILE", type=OutputFile((".csv", ".parquet")),
                   help="the probability table (.csv), or every sample (.parquet: written "
                   "chunk by chunk; a rerun with the same inputs continues where an "
                   "interrupted one stopped)")
    add_run_args(m)
    add_output_args(m)
    m.set_defaults(func=run_montecarlo)


def _write(result, out, plot) -> None:
    if out is not None:
        with atomic_output(out) as tmp:
            result.to_csv(tmp)
    if plot is not None:
        with atomic_output(plot) as tmp:
            result.plot(tmp)


def run_corners(args) -> int:
    params = params_from_args(args)
    with runner_from_args(args) as runner:
        result = friction_corners(params, args.K, imax=args.imax, rel=args.rel, runner=runner)
    _write(result, args.out, args.plot)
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
    for flag in ("--kmin", "--kmax", "--dk"):
        refuse_together(args, "--K", (flag,), "give the gains as a list or as a grid")
    kmin = 16.0 if args.kmin is None else args.kmin
    kmax = 26.0 if args.kmax is None else args.kmax
    dk = 1.0 if args.dk is None else args.dk
    if not args.K:
        grid_size(kmin, kmax, dk, limit=1000)
    params = params_from_args(args)
    if args.imax is not None:
        params = params.replace({"magnet.Imax": args.imax})
    plot, out = args.plot, args.out
    dists, settings = load_distributions(args.dist, params)
    gains = args.K or list(np.arange(kmin, kmax + 0.5 * dk, dk))
    samples = args.samples or settings.get("samples", 1000)
    if samples > MAX_SAMPLES:
        raise EmvaInputError(f"{args.dist}: samples = {samples}: at most {MAX_SAMPLES}")
    seed = args.seed if args.seed is not None else settings.get("seed", 0)
    store = out if out is not None and out.suffix.lower() == ".parquet" else None
    with runner_from_args(args) as runner:
        result = monte_carlo(params, dists, gains, samples=samples, seed=seed,
                             chunk=args.chunk, runner=runner, store=store)
    if result.settings.get("notice"):
        print(f"emva: {result.settings['notice']}", file=sys.stderr)
    _write(result, out if store is None else None, plot)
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
