"""Benchmark: Monte Carlo robustness of the key-on.

1,000 parameter sets with the four friction parameters uniform within ±20 %
(the box of the paper's corner test), each key-on checked at 11 gains from
16 to 26 N, on local processes (2 by default). Reports the wall time and
checks that the estimate agrees with the corner analysis at K = 22 N (every
corner meets the specification at 18 A, so should every sample).

    python benchmarks/bench_montecarlo.py [--samples N] [--workers N] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import emva
from emva.robustness import Distribution, friction_corners, monte_carlo
from emva.runner import make_runner


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    params = emva.load_params()
    dists = [Distribution(k, "uniform", 0.8 * params[k], 1.2 * params[k])
             for k in ("friction.Fc", "friction.Fs", "friction.vs", "friction.b")]
    gains = np.arange(16.0, 26.01, 1.0)
    monte_carlo(params, dists, [22.0], samples=2, seed=0)  # compile / load cache
    t0 = time.perf_counter()
    with make_runner(args.workers) as runner:
        mc = monte_carlo(params, dists, gains, samples=args.samples, seed=0, runner=runner)
    wall = time.perf_counter() - t0
    corners = friction_corners(params, 22.0, samples=2)
    p22 = float(mc.probability[list(gains).index(22.0)])
    agree = corners.all_ok == (p22 == 1.0)
    out = {"samples": args.samples, "gains": len(gains), "workers": args.workers,
           "cpus": os.cpu_count(), "wall_s": wall,
           "keyon_runs_per_s": args.samples * len(gains) / wall,
           "p_at_22N": p22, "corners_all_ok_at_22N": corners.all_ok, "agree": agree,
           "best_gain": mc.best_gain}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"Monte Carlo: {args.samples} samples x {len(gains)} gains on {args.workers} "
              f"workers ({os.cpu_count()} CPUs): {wall:.1f} s wall "
              f"({out['keyon_runs_per_s']:.0f} key-on runs/s); goal < 60 s: "
              f"{'met' if wall < 60 else 'NOT met'}")
        print(f"P(spec) at 22 N = {p22:.3f}; all 16 corners + nominal pass: {corners.all_ok}; "
              f"{'agree' if agree else 'DISAGREE'}")
    return 0 if agree else 1


if __name__ == "__main__":
    raise SystemExit(main())
