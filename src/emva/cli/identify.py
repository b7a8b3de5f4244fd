"""``emva identify``: friction parameters from a measured free response (§III-E)."""

from __future__ import annotations

import argparse

from ..identification import FitOptions, GAOptions, identify, load_free, load_onset
from ._common import (
    PLOT_SUFFIXES,
    add_output_args,
    add_param_args,
    add_run_args,
    check_output_path,
    params_from_args,
    print_json,
    runner_from_args,
    with_timings,
)
from ._outputs import save_atomic, write_text_atomic


def _int_at_least(name: str, lo: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") \
                from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}")
        return value
    return parse


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0 < value < 1:
        raise argparse.ArgumentTypeError("expected a fraction in (0, 1), e.g. 0.5")
    return value


def register(sub) -> None:
    p = sub.add_parser(
        "identify", help="fit friction parameters to a measured free response",
        description="Fit friction parameters to a free response released from the closed "
        "position (CSV: t (s), x (m), optional v (m/s); rows with t < 0 are pre-release "
        "samples at rest), optionally jointly with an onset test (CSV: K (N), t (s), x (m)). "
        "Genetic algorithm over base * [1 - bounds, 1 + bounds], then Levenberg-Marquardt on "
        "J = integral of (x_model - x_exp)^2 dt; standard errors, correlations and profiles "
        "of J tell which parameters the data determine.")
    p.add_argument("data", metavar="DATA.csv", help="free-response record")
    add_param_args(p)
    p.add_argument("--fit", default="Fc,Fs,vs,b", metavar="NAMES",
                   help="comma-separated parameters to fit (default Fc,Fs,vs,b; dotted names "
                   "such as plant.m also work)")
    p.add_argument("--onset", metavar="ONSET.csv",
                   help="onset-test record, fitted jointly (determines Fs)")
    p.add_argument("--seed", type=int, default=0, help="seed of the genetic algorithm")
    p.add_argument("--bounds", type=_fraction, default=0.5,
                   help="search range as a fraction of the base values (default 0.5)")
    p.add_argument("--population", type=_int_at_least("--population", 4), default=32)
    p.add_argument("--generations", type=_int_at_least("--generations", 1), default=25)
    p.add_argument("--no-ga", action="store_true",
                   help="skip the genetic algorithm: Levenberg-Marquardt from the base set")
    p.add_argument("--profile-points", type=_int_at_least("--profile-points", 0), default=9,
                   help="grid of each profile of J (0: no profiles)")
    p.add_argument("--out", metavar="FITTED.toml", help="write the complete fitted set")
    p.add_argument("--table", metavar="FILE.csv", help="write the fitted table as CSV")
    p.add_argument("--profiles-plot", metavar="FILE.png", help="write the profiles of J")
    add_run_args(p)
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    base = params_from_args(args)
    out = check_output_path(args.out, (".toml",), "--out")
    table = check_output_path(args.table, (".csv",), "--table")
    plot = check_output_path(args.plot, PLOT_SUFFIXES, "--plot")
    prof_plot = check_output_path(args.profiles_plot, PLOT_SUFFIXES, "--profiles-plot")
    free = load_free(args.data)
    onset = load_onset(args.onset) if args.onset else None
    ga = None if args.no_ga else GAOptions(population=args.population,
                                           generations=args.generations,
                                           parents=max(2, args.population // 3))
    opts = FitOptions(bounds=args.bounds, ga=ga, profile_points=args.profile_points)
    with runner_from_args(args) as runner:
        result = identify(free, base, args.fit.split(","), onset=onset, options=opts,
                          seed=args.seed, runner=runner)
    if plot is not None:
        save_atomic(plot, result.plot)
    if prof_plot is not None:
        save_atomic(prof_plot, result.plot_profiles)
    if table is not None:
        result.to_csv(table)
    if out is not None:
        write_text_atomic(out, result.to_toml())
    if args.json:
        print_json(with_timings(result.to_dict(), runner))
        return 0
    print(result.table())
    print(f"J = {result.J:.4g} m^2 s (base set: {result.J_base:.4g}); residual std "
          f"{result.noise_std * 1e6:.3g} um over {result.n_samples} samples; "
          f"{result.model_runs} model runs in {result.elapsed:.1f} s")
    for w in result.warnings:
        print(f"warning: {w}")
    for path, what in ((out, "fitted set"), (table, "table"), (plot, "figure"),
                       (prof_plot, "profiles")):
        if path is not None:
            print(f"{what}: {path}")
    return 0
