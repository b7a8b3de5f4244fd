"""``emva strategies``: the key-on strategies head to head."""

from __future__ import annotations

from .._files import atomic_output
from ..strategies.compare import compare_strategies
from ._common import (
    add_output_args,
    add_param_args,
    add_run_args,
    params_from_args,
    print_json,
    runner_from_args,
    with_timings,
)
from ._types import Count, Number

# work bounds: samples per strategy (four strategies) and per detuning point (21 points)
MC_SAMPLES = Count(1, 100_000, "samples")
DETUNING_SAMPLES = Count(0, 10_000, "samples")


def register(sub) -> None:
    p = sub.add_parser("strategies", help="paper's law, energy law, resonance excitation and "
                       "the current-limit bound head to head")
    add_param_args(p)
    p.add_argument("--mc", type=MC_SAMPLES, default=1000,
                   help="Monte Carlo samples per strategy (default 1000)")
    p.add_argument("--detuning-mc", type=DETUNING_SAMPLES, default=200,
                   help="samples per f_drive/f_n point and per single cause (default 200)")
    p.add_argument("--bench-mc", action="store_true",
                   help="run the table's Monte Carlo on the virtual bench (slower)")
    p.add_argument("--seed", type=Count(0, 2**32 - 1, "a seed"), default=0, help="random seed")
    p.add_argument("--K", type=Number("N", 0.0, 200.0, lo_open=True),
                   help="gain of the paper's and the energy law (default control.K)")
    p.add_argument("--imax", type=Number("A", 0.0, 1000.0, lo_open=True),
                   help="current limit (A)")
    add_run_args(p)
    add_output_args(p)
    p.set_defaults(func=run)


def _ms(t) -> str:
    return "   -" if t is None else f"{t * 1e3:7.2f}"


def run(args) -> int:
    params = params_from_args(args)
    if args.imax is not None:
        params = params.replace({"magnet.Imax": args.imax})
    with runner_from_args(args) as runner:
        result = compare_strategies(params, samples=args.mc, seed=args.seed,
                                    detuning_samples=args.detuning_mc, K=args.K,
                                    runner=runner, bench_mc=args.bench_mc)
    if args.plot is not None:
        with atomic_output(args.plot) as tmp:
            result.plot(tmp)
    data = result.to_dict()
    if args.json:
        print_json(with_timings(data, runner))
        return 0
    print(f"{data['samples']} Monte Carlo samples on the {data['monte_carlo_simulator']} "
          f"(seed {data['seed']}): friction ±"
          f"{params['strategies.mc_friction']:.0%}, k ±{params['strategies.mc_stiffness']:.0%}"
          f", m ±{params['strategies.mc_mass']:.0%}; Imax = {data['imax']:g} A, "
          f"f_n = {data['natural_frequency']:.1f} Hz")
    print(f"{'strategy':>10} {'success':>8} {'t_k med':>8} {'t_k p95':>8} {'ideal':>8} "
          f"{'bench':>8} {'E (J)':>6} {'I (A)':>6} {'strokes':>7}  setting")
    print(f"{'':>10} {'':>8} {'(ms)':>8} {'(ms)':>8} {'t_k (ms)':>8} {'t_k (ms)':>8} "
          f"{'bench':>6} {'bench':>6} {'ideal':>7}")
    for r in data["rows"]:
        e = r["energy"]
        print(f"{r['strategy']:>10} {r['success']:8.1%} {_ms(r['t_k_median']):>8} "
              f"{_ms(r['t_k_p95']):>8} {_ms(r['ideal']['t_k']):>8} {_ms(r['bench']['t_k']):>8} "
              f"{'  -' if e is None else f'{e:6.2f}'} {r['peak_current']:6.2f} "
              f"{r['ideal']['strokes']:7d}  {r['setting']}")
    print(f"energy: {data['energy_kind']}")
    v = data["verdict"]
    band = v["resonance_entry_ratios"]
    print(f"resonance (nominal valve) enters for f_drive/f_n in "
          f"{'none' if band is None else f'[{band[0]:g}, {band[1]:g}]'}")
    for cause, success in v["success_by_cause"].items():
        what = "friction only" if cause == "friction" else "k and m only"
        print(f"  {what}: " + ", ".join(f"{k} {s:.1%}" for k, s in success.items()))
    print(f"the bound is the fastest (ideal loop): {data['bound_is_fastest']}")
    print(f"paper's claim: {v['claim']}")

    def said(flag) -> str:
        return "not measured" if flag is None else ("holds" if flag else "does not hold")

    print(f"  needs the resonance frequency: {said(v['frequency_claim_holds'])}; "
          f"suffers mainly from friction: {said(v['friction_claim_holds'])}")
    return 0
