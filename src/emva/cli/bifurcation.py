"""``emva bifurcation``: the closed-loop bifurcation diagram against the gain."""

from __future__ import annotations

from ..bifurcation import OrbitOptions, SweepOptions, bifurcation_analysis
from ..errors import EmvaInputError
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
    p = sub.add_parser(
        "bifurcation", help="bifurcation diagram against the gain (Fig. 7, Table III)",
        description="Brute-force sweeps of u = K sgn(v) (forward from rest, backward from "
        "x = 1 mm) with Poincaré sampling, plus the exact cycles of the return map on "
        "{v = 0, x > x0} continued in K, the equilibrium sets, the describing-function "
        "estimate and the landmarks (fold, sliding, Hopf, grazing, target entry, regions "
        "I-IV), each with its bracketing interval and method.")
    add_param_args(p)
    g = p.add_argument_group("sweep")
    g.add_argument("--kmin", type=positive_float("--kmin"), default=0.0, metavar="N")
    g.add_argument("--kmax", type=positive_float("--kmax"), default=30.0, metavar="N")
    g.add_argument("--dk", type=positive_float("--dk"), default=0.05, metavar="N",
                   help="gain step of the sweeps (default 0.05 N)")
    g.add_argument("--direction", choices=("forward", "backward", "both"), default="both")
    g.add_argument("--imax", type=positive_float("--imax"), nargs="+", metavar="A",
                   help="current limits (default magnet.Imax); several give Table III")
    g.add_argument("--transient", type=positive_float("--transient"), default=0.3,
                   metavar="S", help="discarded time of each run (default 0.3 s)")
    g.add_argument("--samples", type=positive_int("--samples"), default=40,
                   help="Poincaré points kept per gain (default 40)")
    g.add_argument("--no-sweep", action="store_true",
                   help="return map and landmarks only, no brute force")
    g.add_argument("--tol", type=positive_float("--tol"), default=1e-5, metavar="N",
                   help="width of the landmark brackets (default 1e-5 N)")
    g.add_argument("--digital", action="store_true",
                   help="also sweep through the digital bench ([sensor], [coil]; "
                   "docs/digital.md) on the same grid and report the landmark shifts; with "
                   "--plot FILE also FILE-digital-<Imax>A with the bench over the ideal "
                   "diagram (Fig. 15)")
    add_run_args(p)
    p.add_argument("--out", metavar="FILE", help="Poincaré points as a tidy table "
                   "(imax, direction, K, kind, x, v, t): .csv, or .parquet (written sweep "
                   "by sweep; a rerun with the same inputs keeps the finished sweeps)")
    p.add_argument("--table-iii", metavar="FILE.csv",
                   help="landmarks and regions per current limit as CSV (Table III)")
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)
    plot = check_output_path(args.plot, PLOT_SUFFIXES, "--plot")
    out = check_output_path(args.out, (".csv", ".parquet"), "--out")
    table3 = check_output_path(args.table_iii, (".csv",), "--table-iii")
    if out is not None and args.no_sweep:
        raise EmvaInputError("--out writes the sweep's points: drop --no-sweep")
    if args.digital and args.no_sweep:
        raise EmvaInputError("--digital compares brute-force sweeps: drop --no-sweep")
    if args.dk <= 0:
        raise EmvaInputError("--dk 0: expected a gain step > 0 N")
    if args.kmax <= args.kmin:
        raise EmvaInputError(f"--kmax {args.kmax:g} must exceed --kmin {args.kmin:g}")
    directions = ("forward", "backward") if args.direction == "both" else (args.direction,)
    sweep = None if args.no_sweep else SweepOptions(
        kmin=args.kmin, kmax=args.kmax, dk=args.dk, transient=args.transient,
        samples=args.samples)
    orbits = OrbitOptions(kmax=max(30.0, args.kmax), tol=args.tol)
    store = out if out is not None and out.suffix.lower() == ".parquet" else None
    with runner_from_args(args) as runner:
        study = bifurcation_analysis(params, imax=args.imax, directions=directions,
                                     sweep=sweep, orbits=orbits, runner=runner, store=store)
    bench = []
    if args.digital:
        from ..digital import compare_diagrams  # the bench's modules load only when asked

        with runner.progress.stage("digital sweeps", len(study.diagrams), "diagram") as st:
            for d in study.diagrams:
                bench.append(compare_diagrams(d.params, d.table, directions, sweep,
                                              imax=d.imax))
                st.advance()
    if out is not None:
        if store is None:  # the Parquet store is written as the sweeps finish
            study.write(out)
        for b in bench:
            b.table.write(out.with_name(f"{out.stem}-digital-{b.imax:g}A{out.suffix}"))
    if table3 is not None:
        study.write_table_iii(table3)
    if plot is not None:
        study.plot(plot)
        if bench:
            from ..plotting.digital import plot_diagram_comparison

            for b in bench:
                bench_plot = plot.with_name(f"{plot.stem}-digital-{b.imax:g}A{plot.suffix}")
                plot_diagram_comparison(study.table, b, bench_plot)
                if not args.json:
                    print(f"figure (Fig. 15, bench over ideal): {bench_plot}")
    if args.json:
        rows = study.to_dict()
        for row, b in zip(rows, bench, strict=False):
            row["digital"] = b.to_dict()
        print_json(with_timings(rows, runner))
        return 0
    for d in study.diagrams:
        print(f"Imax = {d.imax:g} A")
        for name, lm in d.landmarks.items():
            if lm.K is None:
                print(f"  {name:<13} not found: {lm.method}")
                continue
            lo, hi = lm.interval
            print(f"  {name:<13} K = {lm.K:.6f} N  in [{lo:.6f}, {hi:.6f}]")
        print("  regions: " + ", ".join(f"{r.name} [{r.interval[0]:.4g}, {r.interval[1]:.4g})"
                                        for r in d.regions))
        if d.chains:
            print(f"  sweep: {sum(c.runs for c in d.chains)} runs, {len(d.table)} points")
        for b in bench:
            if b.imax != d.imax:
                continue
            print("  brute-force landmarks   ideal (N)  digital (N)  shift (N)")
            for r in b.shifts:
                print(f"    {r['name']:<20} {r['ideal']:10.3f} {r['digital']:12.3f} "
                      f"{r['shift']:+10.3f}")
    for path, what in ((out, "points"), (table3, "Table III"), (plot, "figure")):
        if path is not None:
            print(f"{what}: {path}")
    return 0
