"""``emva sensitivity``: index (6) of the free response, Figs. 3 and 4."""

from __future__ import annotations

import argparse

from ..identification.problem import resolve_names
from ..sensitivity import DEFAULT_NAMES, FRICTION_NAMES, sensitivity_analysis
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
from ._outputs import save_atomic


def _range(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0 < value < 1:
        raise argparse.ArgumentTypeError("expected a fraction in (0, 1), e.g. 0.2")
    return value


def _odd(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") \
            from None
    if value < 3 or value % 2 == 0:
        raise argparse.ArgumentTypeError("expected an odd integer >= 3 (the grid "
                                         "includes the nominal point)")
    return value


def _short_list(names) -> str:
    return ",".join(n.split(".", 1)[1] for n in names)


def register(sub) -> None:
    p = sub.add_parser(
        "sensitivity", help="sensitivity index (6) of the free response to each parameter",
        description="Index (6): 100 %% x mean over the free oscillation of ((x - x_n)/max|x_n|)^2 "
        "+ ((v - v_n)/max|v_n|)^2, for each parameter varied alone over +-range (Fig. 3) and "
        "for the friction parameters together (Fig. 4), with the ranking; --sobol N adds "
        "Sobol indices (SALib) over the same box.")
    add_param_args(p)
    p.add_argument("--range", type=_range, default=0.2, help="relative range, default 0.2")
    p.add_argument("--steps", type=_odd, default=9, help="grid points (odd), default 9")
    p.add_argument("--names", default=_short_list(DEFAULT_NAMES),
                   help=f"parameters varied alone (default {_short_list(DEFAULT_NAMES)})")
    p.add_argument("--together", default=_short_list(FRICTION_NAMES),
                   help="parameters varied together (default "
                   f"{_short_list(FRICTION_NAMES)})")
    p.add_argument("--sobol", type=int, default=0, metavar="N",
                   help="also Sobol indices with N base samples (a power of two, e.g. 256)")
    p.add_argument("--t-end", type=positive_float("--t-end"), metavar="S",
                   help="horizon (s); default: until the nominal valve sticks")
    p.add_argument("--rate", type=positive_float("--rate"), default=10_000.0, metavar="HZ",
                   help="samples per second of the compared responses, default 10000")
    p.add_argument("--seed", type=int, default=0, help="seed of the Sobol sampling")
    p.add_argument("--out", metavar="FILE.csv", help="write the index table as CSV")
    add_run_args(p)
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)
    plot = check_output_path(args.plot, PLOT_SUFFIXES, "--plot")
    out = check_output_path(args.out, (".csv",), "--out")
    names = resolve_names(args.names.split(","), "--names")
    together = resolve_names(args.together.split(","), "--together")
    with runner_from_args(args) as runner:
        res = sensitivity_analysis(params, names, range_=args.range, steps=args.steps,
                                   together=together, sobol_n=args.sobol, t_end=args.t_end,
                                   rate=args.rate, seed=args.seed, runner=runner)
    if plot is not None:
        save_atomic(plot, res.plot)
    if out is not None:
        res.to_csv(out)
    if args.json:
        print_json(with_timings(res.to_dict(), runner))
        return 0
    print(f"index (6) in % over {res.settings['t_end'] * 1e3:.1f} ms of free oscillation")
    print(res.table())
    print("ranking: " + " > ".join(n.split(".", 1)[1] for n in res.ranking))
    if res.together is not None:
        t = res.together
        print(f"together ({_short_list(t.names)}): " + ", ".join(
            f"{100 * d:+.0f} %: {v:.3g} %" for d, v in zip(t.deltas, t.index, strict=True)))
    if res.sobol is not None:
        s = res.sobol
        print(f"Sobol indices ({s.n_base} base samples, {s.model_runs} runs):")
        for n, a, b in zip(s.names, s.S1, s.ST, strict=True):
            print(f"  {n.split('.', 1)[1]:<6} S1 {a:8.3f}  ST {b:8.3f}")
    print(f"largest index within ±10 %: {res.largest(0.1):.3g} %; {res.model_runs} model runs")
    for path, what in ((plot, "figure"), (out, "table")):
        if path is not None:
            print(f"{what}: {path}")
    return 0
