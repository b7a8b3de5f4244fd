"""Benchmark: every landmark curve of the design atlas in one parameter.

The preset's seven curves (fold, sliding, Hopf, target entry, t_k = t_max,
grazing, impact-energy limit) in the friction scale over [0.6, 1.4]
(:func:`emva.bifurcation.design_atlas`, default options), the curve tasks on
``--workers`` local processes. Reported: wall time (median of ``--repeats``),
the seeds at nominal (the one-parameter analysis and the two scans), the
evaluations of each curve's condition, and the goal (all curves under 30 s
on 2 cores; reported, not enforced: the machine may be shared).

The plain reference does what one would without continuation: the whole
one-parameter analysis (:func:`emva.bifurcation.analyse_orbits`) and the two
gain scans of ``emva tune`` (0.5 N steps, bisected) at each of ``--points``
values of the parameter. Its time on ``--ref-points`` values is measured and
scaled; the curves' points must agree with it to 2e-2 N at those values.

    python benchmarks/bench_atlas.py [--json] [--repeats N] [--workers N]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numpy as np

import emva
from emva.bifurcation import OrbitOptions, analyse_orbits
from emva.bifurcation.atlas import AtlasOptions, _condition, _Valve, design_atlas
from emva.bifurcation.second import SecondParameter
from emva.runner import LocalRunner

GOAL_SECONDS = 30.0
K_TOL = 2e-2


def _reference_point(params, second, p: float) -> dict[str, float | None]:
    valve_params = second.apply(params, p)
    orb = analyse_orbits(valve_params, OrbitOptions(tol=1e-4))
    out = {n: orb.landmarks[n].K for n in ("fold", "sliding", "hopf", "target_entry",
                                           "grazing")}
    valve = _Valve(valve_params)
    grid = np.arange(0.0, 30.0 + 1e-9, 0.5)
    for name in ("tk_tmax", "impact_energy"):
        flags = [_condition(name, valve, float(K), {}) for K in grid]
        j = next((i for i in range(1, grid.size) if flags[i] and not flags[i - 1]), None)
        if j is None:
            out[name] = None
            continue
        lo, hi = float(grid[j - 1]), float(grid[j])
        while hi - lo > 1e-4:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if _condition(name, valve, mid, {}) else (mid, hi)
        out[name] = 0.5 * (lo + hi)
    return out


def run(repeats: int = 3, workers: int = 2, ref_points: int = 3) -> dict:
    params = emva.load_params()
    opts = AtlasOptions((0.6, 1.4))
    design_atlas(params, "friction.scale", AtlasOptions((0.95, 1.05), ("hopf",)))  # warm
    walls, cpus = [], []
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        with LocalRunner(workers) as runner:
            result = design_atlas(params, "friction.scale", opts, runner=runner)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    t0 = time.perf_counter()
    from emva.bifurcation.atlas import _nominal_points

    _nominal_points(params, opts, opts.tol)
    t_seeds = time.perf_counter() - t0
    second = SecondParameter.of("friction.scale", params)
    # the Hopf curve is a closed form on a fixed grid: the continued curves set the count
    points = max(len(c) for n, c in result.curves.items() if n != "hopf")
    ps = np.linspace(0.65, 1.35, ref_points)
    t0 = time.perf_counter()
    refs = [_reference_point(params, second, float(p)) for p in ps]
    t_ref = (time.perf_counter() - t0) / ref_points
    worst = 0.0
    for p, ref in zip(ps, refs, strict=True):
        for name, K in ref.items():
            curve = result.curves.get(name)
            at = curve.at(float(p)) if curve is not None else None
            if K is not None and at is not None:
                worst = max(worst, abs(at - K))
    wall = statistics.median(walls)
    return {
        "curves": {n: len(c) for n, c in result.curves.items()},
        "evaluations": {n: c.evaluations for n, c in result.curves.items()},
        "workers": workers, "wall_seconds_median": wall, "wall_seconds_all": walls,
        "main_process_cpu_seconds": statistics.median(cpus),
        "seeds_seconds": t_seeds, "goal_seconds": GOAL_SECONDS, "goal_met": wall < GOAL_SECONDS,
        "reference_seconds_per_p": t_ref,
        "reference_seconds_for_same_points": t_ref * points,
        "speed_ratio_vs_reference": t_ref * points / wall,
        "reference_points_checked": ref_points,
        "max_difference_N": worst, "agree": worst < K_TOL,
        "robust_gain": result.robust_gain,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--ref-points", type=int, default=3)
    args = ap.parse_args(argv)
    out = run(args.repeats, args.workers, args.ref_points)
    if args.json:
        print(json.dumps(out, indent=2, default=float))
    else:
        print(f"all {len(out['curves'])} curves in the friction scale [0.6, 1.4]: "
              f"{out['wall_seconds_median']:.2f} s wall on {out['workers']} workers, median of "
              f"{len(out['wall_seconds_all'])} (goal < {GOAL_SECONDS:g} s: "
              f"{'met' if out['goal_met'] else 'NOT met'})")
        print(f"  seeds at nominal (one-parameter analysis + two gain scans): "
              f"{out['seeds_seconds']:.2f} s; points per curve {out['curves']}")
        print(f"  condition evaluations per curve: {out['evaluations']}")
        print(f"  plain reference (full 1-D analysis + scans per value of p): "
              f"{out['reference_seconds_per_p']:.2f} s per value, "
              f"{out['reference_seconds_for_same_points']:.1f} s for as many values as the "
              f"longest continued curve has points: {out['speed_ratio_vs_reference']:.1f}x")
        print(f"  curves vs reference at {out['reference_points_checked']} values of p: max "
              f"difference {out['max_difference_N']:.2e} N")
    return 0 if out["agree"] else 1


if __name__ == "__main__":
    sys.exit(main())
