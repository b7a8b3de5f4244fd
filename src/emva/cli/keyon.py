"""``emva keyon``: the first-lift manoeuvre, its specification check and catch."""

from __future__ import annotations

from .._files import atomic_output
from ..digital import digital_keyon_many
from ..errors import EmvaInputError
from ..keyon import PAPER_EXPERIMENT, keyon_many
from ..landing import landing_trace
from ._common import (
    CURRENT,
    GAIN,
    add_output_args,
    add_param_args,
    add_run_args,
    params_from_args,
    print_json,
    runner_from_args,
    with_timings,
)
from ._types import AtMost, Count


def register(sub) -> None:
    p = sub.add_parser(
        "keyon", help="key-on manoeuvre: reach the target region, check the spec, catch",
        description="Drive the valve from rest at x0 into the target region with the "
        "energy-based key-on law, check t_n <= t_k <= t_max and the coil currents, then "
        "catch it on the stop.")
    add_param_args(p)
    p.add_argument("--K", type=GAIN, nargs="+", metavar="N", action=AtMost, max_items=1000,
                   help="control gain(s) (N), at most 1000 of them; several gains run in parallel")
    p.add_argument("--target", choices=("open", "closed"), help="target stop "
                   "(default target.stop)")
    p.add_argument("--law", choices=("paper", "energy"), help="control law "
                   "(default control.law)")
    p.add_argument("--imax", type=CURRENT, metavar="A",
                   help="current limit (A), default magnet.Imax")
    p.add_argument("--no-catch", action="store_true", help="stop at the target entry")
    p.add_argument("--landing", choices=("soft", "feedforward"), help="catch after the entry: "
                   "the soft-landing controller or the paper's feed-forward current "
                   "(docs/landing.md); adds the landing and energy results, and --plot draws "
                   "the last millimetre")
    p.add_argument("--montecarlo", type=Count(1, 100_000, "samples"), metavar="N",
                   help="instead of one run: N seeded "
                   "landings over drawn valves (friction +-20 %%, springs and mass +-5 %%, coil "
                   "resistance +-10 %%, supply 10-14 V) on the ideal loop, or on the bench with "
                   "--digital; the probability of a soft landing with its 95 %% band")
    p.add_argument("--seed", type=Count(0, 2**32 - 1, "a seed"), default=0,
                   help="seed of the --montecarlo draws")
    p.add_argument("--digital", action="store_true", help="also run each gain through the "
                   "digital bench ([sensor], [coil]: sampled loop, sensor, estimator, dead "
                   "zone, hysteresis coils; docs/digital.md) and show both in one table")
    add_run_args(p)
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)
    if args.imax is not None:
        params = params.replace({"magnet.Imax": args.imax})
    if args.montecarlo is not None:
        return _run_montecarlo(args, params)
    plot = args.plot
    gains = args.K if args.K else [params["control.K"]]
    if args.landing is not None and args.no_catch:
        raise EmvaInputError("--landing needs a catch: drop --no-catch")
    with runner_from_args(args) as runner:
        results = keyon_many(params, gains, target=args.target, law=args.law,
                             catch=not args.no_catch, runner=runner,
                             keep_trajectory=plot is not None, landing=args.landing)
    chains = ["ideal"] * len(results)
    if args.digital:
        bench = digital_keyon_many(params, gains, target=args.target, law=args.law,
                                   catch=not args.no_catch, keep_trajectory=plot is not None,
                                   landing=args.landing)
        results = [r for pair in zip(results, bench, strict=True) for r in pair]
        chains = ["ideal", "digital"] * len(bench)
    if plot is not None:
        with atomic_output(plot) as tmp:
            if args.landing is not None:
                from ..plotting.landing import plot_landing

                plot_landing([landing_trace(r) for r in results[-(1 + args.digital):]
                              if r.reached], tmp)
            else:
                results[-1].plot(tmp)
    if args.json:
        rows = [r.to_dict() | ({"chain": c} if args.digital else {})
                for r, c in zip(results, chains, strict=True)]
        print_json(with_timings(rows if len(rows) > 1 else rows[0], runner))
        return 0
    print(f"natural rise time t_n = {results[0].t_n * 1e3:.3f} ms, "
          f"t_max = {results[0].t_max * 1e3:.1f} ms, Imax = {results[0].imax:g} A")
    print(f"{'chain':>7} " * args.digital
          + f"{'K (N)':>7} {'reached':>7} {'t_k (ms)':>9} {'x_k (mm)':>9} {'v_k (m/s)':>9} "
          f"{'i_u (A)':>8} {'i_l (A)':>8} {'spec':>5} {'caught':>6} {'t_seat (ms)':>11} "
          f"{'v_seat':>7}")
    for r, c in zip(results, chains, strict=True):
        print(f"{c:>7} " * args.digital
              + f"{r.K:7.3f} {str(r.reached):>7} {r.t_k * 1e3:9.2f} {r.x_k * 1e3:9.3f} "
              f"{r.v_k:9.3f} {r.i_upper_max:8.2f} {r.i_lower_max:8.2f} "
              f"{'ok' if r.spec_ok else 'FAIL':>5} {str(r.caught):>6} {r.t_seat * 1e3:11.2f} "
              f"{r.v_seat:7.3f}")
        for reason in r.spec_failures:
            print(f"        {reason}")
    if args.landing is not None:
        _print_landing(results, chains, args.digital)
    if args.digital:
        d = bench[0]
        print(f"digital bench: Ts = {d.sample_period * 1e6:g} us, dead zone eps = "
              f"{d.eps:.4g} m/s, estimator lag {d.estimator_delay.phase_deg:.1f} deg "
              f"({d.estimator_delay.delay * 1e3:.3f} ms) at {d.estimator_delay.frequency:.1f} Hz")
    exp = PAPER_EXPERIMENT
    for r, c in zip(results, chains, strict=True):
        if r.K == exp["K"] and r.target == "open":
            print(f"paper's experiment at K = 22 N: entry x = {exp['x_k'] * 1e3:.2f} mm, "
                  f"v = {exp['v_k']:.2f} m/s, whole opening {exp['t_open'] * 1e3:.1f} ms; "
                  f"{'model' if c == 'ideal' else 'bench'}: x = {r.x_k * 1e3:.2f} mm, "
                  f"v = {r.v_k:.2f} m/s, "
                  f"t_k = {r.t_k * 1e3:.1f} ms, "
                  + (f"opening {r.t_seat * 1e3:.1f} ms" if r.caught
                     else "no catch simulated" if args.no_catch else "catch failed"))
    if plot is not None:
        print(f"figure: {plot}")
    return 0


def _print_landing(results, chains, digital: bool) -> None:
    print(f"{'chain':>7} " * digital
          + f"{'K (N)':>7} {'catch':>11} {'v_contact':>9} {'rebounds':>8} {'max (um)':>8} "
          f"{'t_land (ms)':>11} {'i_hold (A)':>10} {'keyon (J)':>9} {'landing (J)':>11} "
          f"{'hold (W)':>8} {'i_peak (A)':>10} {'p_peak (W)':>10}")
    for r, c in zip(results, chains, strict=True):
        s, e = r.landing, r.energy
        if s is None:
            continue
        print(f"{c:>7} " * digital
              + f"{r.K:7.3f} {s.kind:>11} {s.v_contact:9.4f} {s.rebounds:8d} "
              f"{s.max_rebound * 1e6:8.2f} {s.t_landing * 1e3:11.2f} {s.i_hold:10.2f} "
              f"{e.keyon_J:9.3f} {e.landing_J:11.3f} {e.hold_W:8.1f} {e.peak_current_A:10.2f} "
              f"{e.peak_power_W:10.1f}")
        if s.binding is not None:
            print(f"        {'soft landing' if s.kind == 'soft' else 'catch'}: {s.binding}")
    print("energies: " + ", ".join(sorted({f"{c} = {r.energy.basis}" for r, c in
                                           zip(results, chains, strict=True)
                                           if r.energy is not None})))


def _run_montecarlo(args, params) -> int:
    from ..landing_robustness import landing_monte_carlo

    if args.K is not None and len(args.K) > 1:
        raise EmvaInputError("--montecarlo takes one gain: give a single --K")
    with runner_from_args(args) as runner:
        mc = landing_monte_carlo(params, args.montecarlo, seed=args.seed,
                                 K=args.K[0] if args.K else None, kind=args.landing or "soft",
                                 digital=args.digital, runner=runner)
    if args.json:
        print_json(mc.to_dict())
        return 0
    lo, hi = mc.band
    d = mc.to_dict()
    print(f"{mc.n} {mc.kind} landings on the {mc.chain} loop (seed {mc.seed}): "
          f"P(held, v_contact <= {mc.v_target:g} m/s) = {mc.probability:.3f}, 95 % band "
          f"[{lo:.3f}, {hi:.3f}]; median contact {d['v_contact_median']} m/s, "
          f"largest {d['v_contact_max']} m/s")
    return 0
