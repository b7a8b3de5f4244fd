"""``emva identify``: friction parameters from a measured free response (§III-E)."""

from __future__ import annotations

from .._files import atomic_output, write_text_atomic
from ..identification import FitOptions, GAOptions, identify, load_free, load_onset
from ..identification.problem import resolve_names
from ._common import (
    FRACTION,
    PLOT_SUFFIXES,
    SEED,
    add_output_args,
    add_param_args,
    add_run_args,
    params_from_args,
    print_json,
    runner_from_args,
    with_timings,
)
from ._types import Count, InputFile, NameList, OutputFile, refuse_together


def register(sub) -> None:
    p = sub.add_parser(
        "identify", help="fit friction parameters to a measured free response",
        description="Fit friction parameters to a free response released from the closed "
        "position (CSV: t (s), x (m), optional v (m/s); rows with t < 0 are pre-release "
        "samples at rest), optionally jointly with an onset test (CSV: K (N), t (s), x (m)). "
        "Genetic algorithm over base * [1 - bounds, 1 + bounds], then Levenberg-Marquardt on "
        "J = integral of (x_model - x_exp)^2 dt; standard errors, correlations and profiles "
        "of J tell which parameters the data determine.")
    p.add_argument("data", metavar="DATA.csv", type=InputFile("a free-response record"),
                   help="free-response record")
    add_param_args(p)
    p.add_argument("--fit", default="Fc,Fs,vs,b", metavar="NAMES", type=NameList("parameters"),
                   help="comma-separated parameters to fit (default Fc,Fs,vs,b; dotted names "
                   "such as plant.m also work)")
    p.add_argument("--onset", metavar="ONSET.csv", type=InputFile("an onset-test record"),
                   help="onset-test record, fitted jointly (determines Fs)")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the genetic algorithm")
    p.add_argument("--bounds", type=FRACTION, default=0.5,
                   help="search range as a fraction of the base values (default 0.5)")
    p.add_argument("--population", type=Count(4, 10_000, "individuals"),
                   help="genetic algorithm population (default 32)")
    p.add_argument("--generations", type=Count(1, 10_000, "generations"),
                   help="genetic algorithm generations (default 25)")
    p.add_argument("--no-ga", action="store_true",
                   help="skip the genetic algorithm: Levenberg-Marquardt from the base set "
                   "(refuses --population and --generations)")
    p.add_argument("--profile-points", type=Count(0, 1000, "points"), default=9,
                   help="grid of each profile of J (0: no profiles)")
    p.add_argument("--out", metavar="FITTED.toml", type=OutputFile((".toml",)),
                   help="write the complete fitted set")
    p.add_argument("--table", metavar="FILE.csv", type=OutputFile((".csv",)),
                   help="write the fitted table as CSV")
    p.add_argument("--profiles-plot", metavar="FILE.png", type=OutputFile(PLOT_SUFFIXES),
                   help="write the profiles of J")
    add_run_args(p)
    add_output_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    refuse_together(args, "--no-ga", ("--population", "--generations"),
                    "without the genetic algorithm there is no population")
    out, table, plot, prof_plot = args.out, args.table, args.plot, args.profiles_plot
    fit = resolve_names(args.fit.split(","), "--fit")
    base = params_from_args(args)
    free = load_free(args.data)
    onset = load_onset(args.onset) if args.onset else None
    population = 32 if args.population is None else args.population
    generations = 25 if args.generations is None else args.generations
    ga = None if args.no_ga else GAOptions(population=population, generations=generations,
                                           parents=max(2, population // 3))
    opts = FitOptions(bounds=args.bounds, ga=ga, profile_points=args.profile_points)
    with runner_from_args(args) as runner:
        result = identify(free, base, fit, onset=onset, options=opts, seed=args.seed,
                          runner=runner)
    if plot is not None:
        with atomic_output(plot) as tmp:
            result.plot(tmp)
    if prof_plot is not None:
        with atomic_output(prof_plot) as tmp:
            result.plot_profiles(tmp)
    if table is not None:
        with atomic_output(table) as tmp:
            result.to_csv(tmp)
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
