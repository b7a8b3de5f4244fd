"""``emva portrait``: phase portraits at chosen gains (Figs. 8-13)."""

from __future__ import annotations

import csv

from ..bifurcation import OrbitOptions, analyse_orbits, phase_portraits
from ..plotting.bifurcation import plot_phase_portraits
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
        "portrait", help="phase portraits of u = K sgn(v) at chosen gains (Figs. 8-13)",
        description="Trajectories from several initial conditions at each gain, with the "
        "exact stable and unstable cycles of the return map, the equilibrium set and, past "
        "the sliding bifurcation, the separatrix through the edge of the set.")
    add_param_args(p)
    p.add_argument("--K", type=positive_float("--K"), nargs="+", required=True, metavar="N",
                   help="gains, e.g. --K 4.4 4.8 14 19.45 30")
    p.add_argument("--t-end", type=positive_float("--t-end"), default=0.08, metavar="S",
                   help="length of each trajectory (default 0.08 s)")
    p.add_argument("--samples", type=positive_int("--samples"), default=4000,
                   help="samples per trajectory (default 4000)")
    p.add_argument("--no-cycles", action="store_true",
                   help="trajectories only (skip the return-map analysis)")
    add_run_args(p)
    p.add_argument("--out", metavar="FILE.csv", help="every curve as CSV: K, curve, role, x, v")
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)
    plot = check_output_path(args.plot, PLOT_SUFFIXES, "--plot")
    out = check_output_path(args.out, (".csv",), "--out")
    orbits = None
    with runner_from_args(args) as runner:
        if not args.no_cycles:
            with runner.progress.stage("return map", 1, "analysis") as st:
                orbits = analyse_orbits(params, OrbitOptions(
                    kmax=max(30.0, max(args.K) + 1.0), describing_points=10))
                st.advance()
        portraits = phase_portraits(params, args.K, t_end=args.t_end, samples=args.samples,
                                    orbits=orbits, runner=runner)
    if out is not None:
        with out.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["K", "curve", "role", "x", "v"])
            for pp in portraits:
                for j, o in enumerate(pp.orbits):
                    for x, v in zip(o.x, o.v, strict=True):
                        w.writerow([pp.K, j, o.role, repr(float(x)), repr(float(v))])
    if plot is not None:
        plot_phase_portraits(portraits, plot)
    if args.json:
        print_json(with_timings([pp.to_dict() for pp in portraits], runner))
        return 0
    for pp in portraits:
        eq = pp.equilibrium
        rest = (f"equilibrium set [{eq.lo * 1e3:.5f}, {eq.hi * 1e3:.5f}] mm" if eq.stable
                else f"unstable equilibrium x = {eq.unstable * 1e3:.4f} mm")
        cyc = ", ".join(f"{c.kind} cycle x = {c.x * 1e3:.5f} mm (P' = {c.multiplier:.4f})"
                        for c in pp.cycles) or "no cycle from the return map"
        print(f"K = {pp.K:g} N: {rest}; {cyc}; {len(pp.orbits)} curves")
    for path, what in ((out, "curves"), (plot, "figure")):
        if path is not None:
            print(f"{what}: {path}")
    return 0
