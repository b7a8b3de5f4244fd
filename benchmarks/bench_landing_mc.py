"""Benchmark: Monte Carlo of bench landings (the soft catch on the virtual bench).

``--samples`` landings (1,000 by default) over drawn valves (friction ±20 %,
springs and mass ±5 %, coil resistance ±10 %, supply 10-14 V), each a
whole key-on and catch on the virtual bench, on ``--workers`` local
processes (2 by default). The plain reference is the same landings one
after the other in this process, timed on the first ``--reference``
samples; the ratio is printed with the probability of a soft landing and
its 95 % band. The target is 1,000 landings in under 5 minutes on 2 cores.

    python benchmarks/bench_landing_mc.py [--samples N] [--workers N] [--reference N] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import emva
from emva.landing_robustness import landing_monte_carlo
from emva.runner import make_runner


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--reference", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    params = emva.load_params()
    landing_monte_carlo(params, 1, seed=args.seed)  # compile once, outside the timing
    t0 = time.perf_counter()
    ref = landing_monte_carlo(params, args.reference, seed=args.seed)
    t_ref = (time.perf_counter() - t0) / args.reference
    t0 = time.perf_counter()
    with make_runner(args.workers) as runner:
        mc = landing_monte_carlo(params, args.samples, seed=args.seed, runner=runner)
    wall = time.perf_counter() - t0
    per = wall / args.samples
    # same draws, same landings: the first samples agree with the serial reference
    agree = bool((ref.soft == mc.soft[: ref.n]).all())
    out = {"samples": args.samples, "workers": args.workers, "wall_s": wall,
           "per_landing_s": per, "serial_per_landing_s": t_ref, "speedup": t_ref / per,
           "projected_1000_s": 1000 * per, "agrees_with_serial": agree, **mc.to_dict()}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        lo, hi = mc.band
        print(f"{args.samples} bench landings on {args.workers} workers: {wall:.1f} s "
              f"({per * 1e3:.1f} ms each; serial {t_ref * 1e3:.1f} ms each, ratio "
              f"{t_ref / per:.2f}); 1,000 would take {1000 * per:.0f} s")
        print(f"P(soft) = {mc.probability:.3f}, 95 % band [{lo:.3f}, {hi:.3f}]; "
              f"first {ref.n} agree with the serial run: {agree}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
