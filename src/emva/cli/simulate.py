"""``emva simulate``: one closed-loop run of the exact simulator."""

from __future__ import annotations

from ..control import OPEN_LOOP, KeyOnLaw
from ..simulate import simulate
from ._common import (
    PLOT_SUFFIXES,
    add_output_args,
    add_param_args,
    check_output_path,
    finite_float,
    params_from_args,
    positive_float,
    print_json,
)


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate the closed loop u = K sgn(v) from a state",
                       description="Simulate the valve under u = K sgn(v) saturated to the "
                       "coil bounds, exactly at every stick, slip and impact.")
    add_param_args(p)
    p.add_argument("--K", type=positive_float("--K"), help="control gain (N); default "
                   "control.K; 0 with --open-loop for the free valve")
    p.add_argument("--x-init", type=finite_float("--x-init"), metavar="M",
                   help="initial position (m); default x0 = xM/2")
    p.add_argument("--v-init", type=finite_float("--v-init"), default=0.0, metavar="M/S",
                   help="initial velocity (m/s)")
    p.add_argument("--t-end", type=positive_float("--t-end"), default=0.5, metavar="S",
                   help="end time (s), default 0.5")
    p.add_argument("--no-kickoff", action="store_true", help="no kick-off pulse at the start")
    p.add_argument("--open-loop", action="store_true", help="no control: the free valve")
    p.add_argument("--samples", type=int, default=2001, help="number of output samples")
    p.add_argument("--out", metavar="FILE.csv", help="write the samples t,x,v,u as CSV")
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)
    plot = check_output_path(args.plot, PLOT_SUFFIXES, "--plot")
    out = check_output_path(args.out, (".csv",), "--out")
    if args.open_loop:
        law = OPEN_LOOP
    else:
        law = KeyOnLaw.from_params(params, kickoff=not args.no_kickoff)
        if args.K is not None:
            law = law.with_gain(args.K)
    traj = simulate(params, law, x_init=args.x_init, v_init=args.v_init, t_end=args.t_end,
                    t_eval=max(args.samples, 2))
    if out is not None:
        traj.to_csv(out)
    if plot is not None:
        traj.plot(plot)
    if args.json:
        print_json(traj.to_dict(events=True))
    else:
        f = traj.final
        print(f"status {traj.status}: t = {f['t']:.6g} s, x = {f['x'] * 1e3:.6g} mm, "
              f"v = {f['v']:.6g} m/s; {traj.stats['events']} events, "
              f"{traj.stats['steps']} steps")
        for name in ("turn", "impact", "stick", "rest_on_stop"):
            n = len(traj.events.of_kind(name))
            if n:
                print(f"  {name}: {n}")
        if plot is not None:
            print(f"figure: {plot}")
        if out is not None:
            print(f"samples: {out}")
    return 0
