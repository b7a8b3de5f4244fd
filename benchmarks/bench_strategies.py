"""Benchmark: the key-on strategies compared, the whole table of ``emva strategies``.

On the preset: 1,000 Monte Carlo samples per strategy (four strategies, the
same draws), the detuning sweep (21 ratios x 200 samples), the two
single-cause Monte Carlos, the time-energy front and the nominal runs on the
ideal loop and the bench, on local processes (2 by default). Goal: under
3 minutes on 2 cores. The plain reference, in the same run: the paper's law
through ``emva.keyon`` on the first samples, one after the other; its key-on
times must equal the comparison's, and the ratio of the per-run costs is
printed.

    python benchmarks/bench_strategies.py [--samples N] [--workers N] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import emva
from emva.robustness import _draw
from emva.runner import make_runner
from emva.strategies.compare import compare_strategies, uncertainty_distributions


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--reference", type=int, default=40, help="samples of the plain reference")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    params = emva.load_params()
    compare_strategies(params, samples=2, detuning_samples=0)  # compile / cache
    t0 = time.perf_counter()
    with make_runner(args.workers) as runner:
        result = compare_strategies(params, samples=args.samples, seed=0, runner=runner)
    wall = time.perf_counter() - t0

    # plain reference: the paper's law on the same draws through the public key-on
    sets, _, _ = _draw(params, uncertainty_distributions(params), args.samples, 0)
    n_ref = min(args.reference, args.samples)
    t1 = time.perf_counter()
    ref = [emva.keyon(p, params["control.K"], catch=False, samples=2, keep_trajectory=False,
                      t_end=1.05 * p["target.t_max"]) for p in sets[:n_ref]]
    per_ref = (time.perf_counter() - t1) / n_ref
    mc = result.monte_carlo
    i = mc.strategies.index("paper")
    mine = np.where(mc.reached[i, :n_ref], mc.t_k[i, :n_ref], np.nan)
    theirs = np.array([r.t_k for r in ref])
    agree = bool(np.allclose(mine, theirs, rtol=0, atol=1e-12, equal_nan=True))
    runs = mc.samples * len(mc.strategies) + sum(a.samples * len(a.strategies)
                                                 for a in result.attribution.values())
    runs += result.detuning.samples * result.detuning.ratios.size
    per_run = wall / runs
    out = {"samples": args.samples, "workers": args.workers, "cpus": os.cpu_count(),
           "wall_s": wall, "keyon_runs": runs, "per_run_ms": per_run * 1e3,
           "reference_per_run_ms": per_ref * 1e3, "speedup_vs_reference": per_ref / per_run,
           "agree_with_keyon": agree, "goal_s": 180.0, "goal_met": wall < 180.0,
           "success": dict(zip(mc.strategies, map(float, mc.success()), strict=True))}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"strategies: {args.samples} samples x {len(mc.strategies)} strategies, "
              f"{runs} key-on runs in all, on {args.workers} workers ({os.cpu_count()} CPUs): "
              f"{wall:.1f} s wall; goal < 180 s: {'met' if wall < 180 else 'NOT met'}")
        print(f"per run {per_run * 1e3:.2f} ms against {per_ref * 1e3:.2f} ms for the plain "
              f"emva.keyon loop: ratio {per_ref / per_run:.2f}; key-on times "
              f"{'agree' if agree else 'DISAGREE'} on the first {n_ref} samples")
    return 0 if agree and wall < 180 else 1


if __name__ == "__main__":
    raise SystemExit(main())
