"""Benchmark: compiled simulator against the plain scipy reference.

The same 0.5 s closed-loop run (preset ``dibernardo2012``, ``K = 22`` N, from
rest at ``x0`` with the preset kick-off) by :func:`emva.simulate` and by
:func:`reference_sim.simulate_reference`. The first call of the compiled
simulator (compilation or cache load) is excluded; the median of repeated
runs is reported for both. The turning points (``turn``/``stick`` events)
must agree to 1e-7 m.

    python benchmarks/bench_simulate.py [--json] [--repeats N] [--ref-tight]

The reference runs like for like by default: scipy's RK45 (the same
Dormand-Prince 5(4) pair as the kernel) with the kernel's default tolerances
and largest step; ``--ref-tight`` uses DOP853 at rtol 1e-11 instead (the
setting the tests use as the truth).

Exit status 0 when the turning points agree, 1 otherwise. The speed goals
(at least 200x, under 2 ms per compiled run) are reported, not enforced: the
numbers depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from reference_sim import simulate_reference, turning_points  # noqa: E402

import emva  # noqa: E402

T_END = 0.5
GAIN = 22.0
X_TOL = 1e-7
GOAL_RATIO = 200.0
GOAL_SECONDS = 2e-3


def _median_time(fn: Any, repeats: int) -> tuple[float, list[float], float, Any]:
    """Median wall time, all wall times, median CPU time of this process, last result.

    The CPU time is less sensitive than the wall time to other work on a
    shared machine."""
    times, cpu = [], []
    result = None
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(times), times, statistics.median(cpu), result


def reference_settings(tight: bool) -> dict[str, Any]:
    """Like for like by default: the kernel's own method (Dormand-Prince 5(4),
    scipy's RK45), tolerances and largest step; ``tight``: DOP853 at 1e-11."""
    if tight:
        return {"method": "DOP853", "rtol": 1e-11, "atol_x": 1e-14, "atol_v": 1e-11,
                "max_step": emva.SimulationOptions().h_max}
    o = emva.SimulationOptions()
    return {"method": "RK45", "rtol": o.rtol, "atol_x": o.atol_x, "atol_v": o.atol_v,
            "max_step": o.h_max}


def run(repeats: int = 50, ref_repeats: int = 3, tight: bool = False) -> dict[str, Any]:
    params = emva.load_params(preset="dibernardo2012")
    law = emva.KeyOnLaw.from_params(params).with_gain(GAIN)
    x0 = params.x0
    settings = reference_settings(tight)

    def compiled() -> emva.Trajectory:
        return emva.simulate(params, law, x_init=x0, v_init=0.0, t_end=T_END)

    def reference() -> Any:
        return simulate_reference(params, law, x_init=x0, v_init=0.0, t_end=T_END, **settings)

    t0 = time.perf_counter()
    compiled()  # compile or load the cache: excluded
    first_call = time.perf_counter() - t0
    t_comp, comp_times, cpu_comp, traj = _median_time(compiled, repeats)
    t_ref, ref_times, cpu_ref, ref = _median_time(reference, ref_repeats)

    tc, xc = turning_points(traj.events)
    tr, xr = turning_points(ref)
    same_count = tc.size == tr.size
    n = min(tc.size, tr.size)
    dx = float(np.max(np.abs(xc[:n] - xr[:n]))) if n else float("nan")
    dt = float(np.max(np.abs(tc[:n] - tr[:n]))) if n else float("nan")
    agree = bool(same_count and n > 0 and dx <= X_TOL)
    ratio = t_ref / t_comp
    return {
        "run": {"preset": "dibernardo2012", "K": GAIN, "t_end": T_END, "x_init": x0,
                "v_init": 0.0, "kickoff": {"duration": law.kickoff.duration,
                                           "force": law.kickoff.force}
                if law.kickoff else None},
        "machine": {"cpus": os.cpu_count(), "load_average": list(os.getloadavg())},
        "compiled": {"median_s": t_comp, "min_s": min(comp_times), "cpu_median_s": cpu_comp,
                     "repeats": repeats,
                     "first_call_s": first_call, "status": traj.status,
                     "stats": traj.stats},
        "reference": {"median_s": t_ref, "min_s": min(ref_times), "cpu_median_s": cpu_ref,
                      "repeats": ref_repeats,
                      "status": ref.status, "stats": ref.stats, "settings": settings},
        "ratio": ratio,
        "ratio_cpu": cpu_ref / cpu_comp if cpu_comp > 0 else float("nan"),
        "turning_points": {"compiled": int(tc.size), "reference": int(tr.size),
                           "max_dx_m": dx, "max_dt_s": dt, "tolerance_m": X_TOL,
                           "agree": agree},
        "goals": {"ratio_at_least": GOAL_RATIO, "ratio_met": ratio >= GOAL_RATIO,
                  "compiled_under_s": GOAL_SECONDS, "time_met": t_comp < GOAL_SECONDS},
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--repeats", type=int, default=50, help="compiled runs (median)")
    ap.add_argument("--ref-repeats", type=int, default=3, help="reference runs (median)")
    ap.add_argument("--ref-tight", action="store_true",
                    help="reference with DOP853 at rtol 1e-11 instead of the kernel's settings")
    args = ap.parse_args(argv)
    res = run(max(args.repeats, 1), max(args.ref_repeats, 1), tight=args.ref_tight)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        c, r, tp, g = res["compiled"], res["reference"], res["turning_points"], res["goals"]
        load = res["machine"]["load_average"][0]
        print(f"0.5 s closed loop, preset dibernardo2012, K = {GAIN:g} N, from rest at x0 "
              f"with kick-off ({os.cpu_count()} CPUs, load {load:.2f})")
        print(f"  compiled : {c['median_s'] * 1e3:9.3f} ms  median of {c['repeats']} "
              f"(min {c['min_s'] * 1e3:.3f} ms; first call {c['first_call_s']:.2f} s excluded; "
              f"{c['stats']['steps']} steps, {c['stats']['events']} events)")
        print(f"  reference: {r['median_s'] * 1e3:9.3f} ms  median of {r['repeats']} "
              f"(solve_ivp {r['settings']['method']} rtol {r['settings']['rtol']:g} event loop, "
              f"{r['stats']['segments']} segments, {r['stats']['rhs_evaluations']} rhs)")
        print(f"  CPU time : compiled {c['cpu_median_s'] * 1e3:.3f} ms, reference "
              f"{r['cpu_median_s'] * 1e3:.1f} ms, ratio {res['ratio_cpu']:.1f} x")
        print(f"  ratio    : {res['ratio']:9.1f} x   (goal >= {GOAL_RATIO:g} x: "
              f"{'met' if g['ratio_met'] else 'NOT met'}; goal < {GOAL_SECONDS * 1e3:g} ms: "
              f"{'met' if g['time_met'] else 'NOT met'})")
        print(f"  turning points: {tp['compiled']} vs {tp['reference']}, max |dx| = "
              f"{tp['max_dx_m']:.3g} m, max |dt| = {tp['max_dt_s']:.3g} s "
              f"(tolerance {X_TOL:g} m: {'agree' if tp['agree'] else 'DISAGREE'})")
    return 0 if res["turning_points"]["agree"] else 1


if __name__ == "__main__":
    sys.exit(main())
