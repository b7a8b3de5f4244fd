"""``emva tune``: admissible gain interval per current limit (Table IV)."""

from __future__ import annotations

from .._files import atomic_output
from ..tuning import ImpactLimit, tune
from ._common import (
    CURRENT,
    FRACTION,
    GAIN,
    add_output_args,
    add_param_args,
    add_run_args,
    params_from_args,
    print_json,
    runner_from_args,
    with_timings,
)
from ._types import AtMost, Number, OutputFile, grid_size


def register(sub) -> None:
    p = sub.add_parser(
        "tune", help="admissible gain interval for each Imax, and the common interval",
        description="For each current limit, the gains for which the key-on meets the "
        "specification and the uncaught closed loop stays out of the high-energy impacting "
        "regime; interval ends by bisection.")
    add_param_args(p)
    p.add_argument("--imax", type=CURRENT, nargs="+", metavar="A", action=AtMost, max_items=20,
                   default=[12.0, 14.0, 16.0, 18.0, 20.0], help="current limits (A)")
    p.add_argument("--tmax", type=Number("s", 0.0, 10.0, lo_open=True), metavar="S",
                   help="largest key-on time (s), default target.t_max")
    p.add_argument("--target", choices=("open", "closed"), help="target stop (default "
                   "target.stop)")
    p.add_argument("--impact-energy", type=FRACTION, default=0.05,
                   metavar="FRACTION", help="largest steady impact energy as a fraction of "
                   "the spring energy at the stop (default 0.05)")
    p.add_argument("--kmin", type=GAIN, default=14.0, metavar="N",
                   help="first gain of the scan (default 14 N)")
    p.add_argument("--kmax", type=GAIN, default=32.0, metavar="N",
                   help="last gain of the scan (default 32 N)")
    p.add_argument("--dk", type=Number("N", 0.0, 100.0, lo_open=True), default=0.5,
                   metavar="N", help="scan step (N; at most 20000 gains)")
    p.add_argument("--tol", type=Number("N", 0.0, 10.0, lo_open=True), default=0.01,
                   metavar="N",
                   help="bisection tolerance on the interval ends (N)")
    p.add_argument("--out", metavar="FILE.csv", type=OutputFile((".csv",)),
                   help="write Table IV as CSV")
    add_run_args(p)
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    grid_size(args.kmin, args.kmax, args.dk)
    params = params_from_args(args)
    plot, out = args.plot, args.out
    limit = ImpactLimit(energy_fraction=args.impact_energy)
    with runner_from_args(args) as runner:
        result = tune(params, args.imax, t_max=args.tmax, target=args.target,
                      k_range=(args.kmin, args.kmax), dk=args.dk, tol=args.tol,
                      limit=limit, runner=runner)
    if out is not None:
        with atomic_output(out) as tmp:
            result.to_csv(tmp)
    if plot is not None:
        with atomic_output(plot) as tmp:
            result.plot(tmp)
    if args.json:
        print_json(with_timings(result.to_dict(), runner))
        return 0
    print(f"key-on spec: t_n = {result.t_n * 1e3:.2f} ms <= t_k <= {result.t_max * 1e3:.0f} ms; "
          f"steady impact speed <= {result.speed_limit:.3f} m/s "
          f"({result.limit.energy_fraction:.0%} of the stored energy)")
    print(f"{'Imax (A)':>9} {'K_min (N)':>10} {'K_max (N)':>10}  upper end set by")
    for i in result.intervals:
        print(f"{i.imax:9.1f} {i.k_min:10.2f} {i.k_max:10.2f}  {i.limited_by}")
    if result.common is None:
        print("no gain meets the specification for every Imax")
    else:
        print(f"common interval: [{result.common[0]:.2f}, {result.common[1]:.2f}] N")
    for path in (out, plot):
        if path is not None:
            print(f"written: {path}")
    return 0
