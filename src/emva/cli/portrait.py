"""``emva portrait``: phase portraits at chosen gains (Figs. 8-13)."""

from __future__ import annotations

import csv

from .._files import atomic_output
from ..bifurcation import OrbitOptions, analyse_orbits, phase_portraits
from ..plotting.bifurcation import plot_phase_portraits
from ._common import (
    GAIN,
    add_output_args,
    add_param_args,
    add_run_args,
    params_from_args,
    print_json,
    runner_from_args,
    with_timings,
)
from ._types import AtMost, Count, Number, OutputFile


def register(sub) -> None:
    p = sub.add_parser(
        "portrait", help="phase portraits of u = K sgn(v) at chosen gains (Figs. 8-13)",
        description="Trajectories from several initial conditions at each gain, with the "
        "exact stable and unstable cycles of the return map, the equilibrium set and, past "
        "the sliding bifurcation, the separatrix through the edge of the set.")
    add_param_args(p)
    p.add_argument("--K", type=GAIN, nargs="+", required=True, metavar="N", action=AtMost,
                   max_items=50, help="gains, e.g. --K 4.4 4.8 14 19.45 30 (at most 50)")
    p.add_argument("--t-end", type=Number("s", 0.0, 10.0, lo_open=True), default=0.08,
                   metavar="S", help="length of each trajectory (default 0.08 s)")
    p.add_argument("--samples", type=Count(2, 20_000, "samples"), default=4000,
                   help="samples per trajectory (default 4000)")
    p.add_argument("--no-cycles", action="store_true",
                   help="trajectories only (skip the return-map analysis)")
    add_run_args(p)
    p.add_argument("--out", metavar="FILE.csv", type=OutputFile((".csv",)),
                   help="every curve as CSV: K, curve, role, x, v")
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)
    plot, out = args.plot, args.out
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
        with atomic_output(out) as tmp, tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["K", "curve", "role", "x", "v"])
            for pp in portraits:
                for j, o in enumerate(pp.orbits):
                    for x, v in zip(o.x, o.v, strict=True):
                        w.writerow([pp.K, j, o.role, repr(float(x)), repr(float(v))])
    if plot is not None:
        with atomic_output(plot) as tmp:
            plot_phase_portraits(portraits, tmp)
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
