"""``emva tune``: admissible gain interval per current limit (Table IV)."""

from __future__ import annotations

from ..tuning import ImpactLimit, tune
from ._common import (
    PLOT_SUFFIXES,
    add_output_args,
    add_param_args,
    add_run_args,
    check_output_path,
    params_from_args,
    positive_float,
    print_json,
    runner_from_args,
    with_timings,
)


def register(sub) -> None:
    p = sub.add_parser(
        "tune", help="admissible gain interval for each Imax, and the common interval",
        description="For each current limit, the gains for which the key-on meets the "
        "specification and the uncaught closed loop stays out of the high-energy impacting "
        "regime; interval ends by bisection.")
    add_param_args(p)
    p.add_argument("--imax", type=positive_float("--imax"), nargs="+", metavar="A",
                   default=[12.0, 14.0, 16.0, 18.0, 20.0], help="current limits (A)")
    p.add_argument("--tmax", type=positive_float("--tmax"), metavar="S",
                   help="largest key-on time (s), default target.t_max")
    p.add_argument("--target", choices=("open", "closed"))
    p.add_argument("--impact-energy", type=positive_float("--impact-energy"), default=0.05,
                   metavar="FRACTION", help="largest steady impact energy as a fraction of "
                   "the spring energy at the stop (default 0.05)")
    p.add_argument("--kmin", type=positive_float("--kmin"), default=14.0)
    p.add_argument("--kmax", type=positive_float("--kmax"), default=32.0)
    p.add_argument("--dk", type=positive_float("--dk"), default=0.5, help="scan step (N)")
    p.add_argument("--tol", type=positive_float("--tol"), default=0.01,
                   help="bisection tolerance on the interval ends (N)")
    p.add_argument("--out", metavar="FILE.csv", help="write Table IV as CSV")
    add_run_args(p)
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)
    plot = check_output_path(args.plot, PLOT_SUFFIXES, "--plot")
    out = check_output_path(args.out, (".csv",), "--out")
    limit = ImpactLimit(energy_fraction=args.impact_energy)
    with runner_from_args(args) as runner:
        result = tune(params, args.imax, t_max=args.tmax, target=args.target,
                      k_range=(args.kmin, args.kmax), dk=args.dk, tol=args.tol,
                      limit=limit, runner=runner)
    if out is not None:
        result.to_csv(out)
    if plot is not None:
        result.plot(plot)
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
