"""Benchmark: seconds per identification.

Synthesises the judged round trip (every fitted friction parameter 30 % away
from the preset: Fc and vs down, Fs and b up; 5 µm noise at 50 kHz, 50 ms
free response; onset test at K = 10, 10.5, ..., 21 N, 8 ms each) and times
:func:`emva.identification.identify` from the preset for three settings:

* ``quick``: GA 16 x 8, no profiles (what the tests run);
* ``default``: the command-line defaults (GA 32 x 25, profiles of 9 points);
* ``joint``: the defaults with the onset record fitted jointly.

Each case reports wall seconds (median of ``--repeats``), model runs, runs
per second and the errors against the true values. The first call (numba
cache load, worker start-up) is excluded.

    python benchmarks/bench_identify.py [--json] [--repeats N] [--workers N]
    python benchmarks/bench_identify.py --corners [--json]

``--corners`` instead runs the round trip at all 16 corners of the ±30 %
box with the quick settings, free response alone and jointly with the onset
test, and reports the largest errors, how often Fs and vs were flagged, and
whether the reported intervals covered the truth (the table of
docs/identification.md).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import time
from typing import Any

import numpy as np

from emva import load_params
from emva.identification import FitOptions, GAOptions, identify, synth_free, synth_onset
from emva.runner import make_runner

FACTORS = {"Fc": 0.7, "Fs": 1.3, "vs": 0.7, "b": 1.3}


def _cases() -> dict[str, tuple[FitOptions, bool]]:
    return {
        "quick": (FitOptions(ga=GAOptions(16, 8, 6), profile_points=0), False),
        "default": (FitOptions(), False),
        "joint": (FitOptions(), True),
    }


def run(repeats: int = 3, workers: int = 2) -> dict[str, Any]:
    preset = load_params()
    truth = preset.replace({f"friction.{k}": preset[f"friction.{k}"] * f
                            for k, f in FACTORS.items()})
    free = synth_free(truth, seed=11)
    onset = synth_onset(truth, np.arange(10.0, 21.01, 0.5), t_end=0.008, seed=12)
    identify(free, preset, options=FitOptions(ga=GAOptions(8, 1, 4), profile_points=0))
    out: dict[str, Any] = {"machine": {"cpus": os.cpu_count(), "workers": workers},
                           "cases": {}}
    for name, (opts, joint) in _cases().items():
        times, res = [], None
        for _ in range(repeats):
            t0 = time.perf_counter()
            with make_runner(workers) as runner:
                res = identify(free, preset, onset=onset if joint else None, options=opts,
                               seed=1, runner=runner)
            times.append(time.perf_counter() - t0)
        assert res is not None
        sec = statistics.median(times)
        out["cases"][name] = {
            "seconds": sec, "all_seconds": times, "model_runs": res.model_runs,
            "runs_per_second": res.model_runs / sec,
            "rel_error": {k: res[k].value / truth[f"friction.{k}"] - 1 for k in FACTORS},
            "rel_stderr": {k: res[k].rel_stderr for k in FACTORS},
            "determined": {k: res[k].determined for k in FACTORS},
            "stages": [s.to_dict() for s in res.stages],
        }
    return out


def corners(workers: int = 2) -> dict[str, Any]:
    preset = load_params()
    quick = FitOptions(ga=GAOptions(16, 8, 6), profile_points=5)
    runner = make_runner(workers)
    rows = []
    for signs in itertools.product((-1, 1), repeat=4):
        f = {k: 1 + 0.3 * s for k, s in zip(FACTORS, signs, strict=True)}
        truth = preset.replace({f"friction.{k}": preset[f"friction.{k}"] * v
                                for k, v in f.items()})
        free = synth_free(truth, seed=11)
        onset = synth_onset(truth, np.arange(10.0, 21.01, 0.5), t_end=0.008, seed=12)
        alone = identify(free, preset, options=quick, seed=1, runner=runner)
        joint = identify(free, preset, onset=onset,
                         options=FitOptions(ga=quick.ga, profile_points=0), seed=1,
                         runner=runner)
        row: dict[str, Any] = {"factors": f}
        for tag, res in (("free", alone), ("joint", joint)):
            row[tag] = {k: {"rel_error": res[k].value / truth[f"friction.{k}"] - 1,
                            "determined": res[k].determined,
                            "covered": res[k].interval[0] <= truth[f"friction.{k}"]
                            <= res[k].interval[1]
                            and abs(res[k].value - truth[f"friction.{k}"])
                            <= 2 * res[k].stderr}
                        for k in FACTORS}
            row[tag]["seconds"] = res.elapsed
        rows.append(row)
    runner.close()

    def worst(tag: str, k: str) -> float:
        return max(abs(r[tag][k]["rel_error"]) for r in rows)

    summary = {
        "free_max_error": {k: worst("free", k) for k in FACTORS},
        "joint_max_error": {k: worst("joint", k) for k in FACTORS},
        "free_flagged": {k: sum(not r["free"][k]["determined"] for r in rows)
                         for k in ("Fs", "vs")},
        "free_covered": {k: sum(r["free"][k]["covered"] for r in rows) for k in ("Fs", "vs")},
        "cases": len(rows),
    }
    return {"summary": summary, "rows": rows}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--corners", action="store_true", help="the 16-corner round trip")
    args = ap.parse_args()
    if args.corners:
        res = corners(args.workers)
        if args.json:
            print(json.dumps(res, indent=2))
            return 0
        s = res["summary"]
        for key in ("free_max_error", "joint_max_error"):
            print(f"{key:<16} " + ", ".join(f"{k} {100 * v:.2f} %" for k, v in s[key].items()))
        print(f"Fs, vs flagged (free response alone): {s['free_flagged']} of {s['cases']}; "
              f"truth covered: {s['free_covered']}")
        return 0
    res = run(args.repeats, args.workers)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"{os.cpu_count()} CPUs, {args.workers} workers, median of {args.repeats}")
    for name, c in res["cases"].items():
        errs = ", ".join(f"{k} {100 * v:+.2f} %" + ("" if c["determined"][k] else " (flagged)")
                         for k, v in c["rel_error"].items())
        print(f"{name:<8} {c['seconds']:7.2f} s  {c['model_runs']:>7} runs "
              f"({c['runs_per_second']:.0f}/s)  {errs}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
