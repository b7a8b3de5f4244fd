"""``emva simulate``: one closed-loop run of the exact simulator."""

from __future__ import annotations

from .._files import atomic_output
from ..control import OPEN_LOOP, KeyOnLaw
from ..simulate import simulate
from ._common import GAIN, add_output_args, add_param_args, params_from_args, print_json
from ._types import Count, Number, OutputFile, refuse_together


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate the closed loop u = K sgn(v) from a state",
                       description="Simulate the valve under u = K sgn(v) saturated to the "
                       "coil bounds, exactly at every stick, slip and impact.")
    add_param_args(p)
    p.add_argument("--K", type=GAIN, metavar="N",
                   help="control gain (N); default control.K")
    p.add_argument("--x-init", type=Number("m", -1.0, 1.0), metavar="M",
                   help="initial position (m); default x0 = xM/2")
    p.add_argument("--v-init", type=Number("m/s", -100.0, 100.0), default=0.0, metavar="M/S",
                   help="initial velocity (m/s)")
    p.add_argument("--t-end", type=Number("s", 0.0, 100.0, lo_open=True), default=0.5,
                   metavar="S", help="end time (s), default 0.5")
    p.add_argument("--no-kickoff", action="store_true", help="no kick-off pulse at the start")
    p.add_argument("--open-loop", action="store_true", help="no control: the free valve "
                   "(refuses --K and --no-kickoff)")
    p.add_argument("--samples", type=Count(2, 1_000_000, "samples"), default=2001,
                   help="number of output samples (default 2001)")
    p.add_argument("--out", metavar="FILE.csv", type=OutputFile((".csv",)),
                   help="write the samples t,x,v,u as CSV")
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    refuse_together(args, "--open-loop", ("--K", "--no-kickoff"),
                    "the free valve has no gain and no kick-off")
    params = params_from_args(args)
    plot, out = args.plot, args.out
    if args.open_loop:
        law = OPEN_LOOP
    else:
        law = KeyOnLaw.from_params(params, kickoff=not args.no_kickoff)
        if args.K is not None:
            law = law.with_gain(args.K)
    traj = simulate(params, law, x_init=args.x_init, v_init=args.v_init, t_end=args.t_end,
                    t_eval=args.samples)
    if out is not None:
        with atomic_output(out) as tmp:
            traj.to_csv(tmp)
    if plot is not None:
        with atomic_output(plot) as tmp:
            traj.plot(tmp)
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
