"""Random valid valves through the simulator: how does each run end?

Draws parameter sets within the schema's ranges (log-uniform between a
positive lower bound, or 1e-6 of the upper bound, and the upper bound; the
stops and targets placed where the cross-checks allow them; sets the
validation refuses are counted and redrawn), runs each through
``emva.simulate`` (0.2 s from a random state, key-on law with or without its
kick-off, or open loop) and ``emva.keyon`` (a random gain, with the catch),
and prints the counts of each status, the crashes, the runs that logged one
event twice at one instant, and the limit statuses (``max_steps``,
``max_events``, ``step_size_underflow``) of valves with ``r < 1``.

    python benchmarks/random_valves.py [--n 10000] [--seed 0] [--json]
    python benchmarks/random_valves.py --seed 1 --sets 912 3171 --dump DIR

A count, not a timing: the sets are the same for a given seed (set ``i`` is
the ``i``-th valid draw, whatever ``--seconds`` cut). ``--sets`` runs only
the listed sets (the others are drawn and skipped, so a set is reproduced
in seconds); ``--dump DIR`` writes every limit case with ``r < 1`` to
``DIR/set_<i>_<kind>.json`` (the raw parameters and how it was run, the
layout of the limit cases in ``tests/data``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

import emva
from emva.errors import EmvaInputError
from emva.params import SCHEMA

LIMITS = {"max_steps", "max_events", "step_size_underflow"}
DRAWN = ("plant", "friction", "impact", "magnet", "control")


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    lo = lo if lo > 0 else hi * 1e-6
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def draw(rng: np.random.Generator) -> dict[str, Any]:
    """One raw parameter mapping within the schema's ranges."""
    raw: dict[str, dict[str, Any]] = {}
    for section in DRAWN:
        raw[section] = {}
        for key in SCHEMA[section]:
            if key.kind is float and key.lo is not None and key.hi is not None:
                raw[section][key.name] = _log_uniform(rng, key.lo, key.hi)
    p, f, c = raw["plant"], raw["friction"], raw["control"]
    p["x_min"] = p["xM"] * rng.uniform(0.0, 0.5)
    p["x_max"] = p["xM"] * rng.uniform(0.5, 1.0)
    f["Fs"] = f["Fc"] * (1.0 + rng.exponential(1.0))
    f["Fs"] = min(f["Fs"], 1e4)
    f["Fc"] = min(f["Fc"], f["Fs"])
    raw["impact"]["r"] = float(rng.choice([rng.uniform(0, 1), 0.0, 1.0], p=[0.9, 0.05, 0.05]))
    raw["magnet"]["law"] = "inverse_square"
    c["law"] = str(rng.choice(["paper", "energy"]))
    c["kickoff_direction"] = str(rng.choice(["open", "closed"]))
    c["kickoff_pulses"] = int(rng.choice([1, 2]))
    span = p["x_max"] - p["x_min"]
    raw["target"] = {"x_open": p["x_max"] - span * rng.uniform(0, 0.2),
                     "x_closed": p["x_min"] + span * rng.uniform(0, 0.2),
                     "rx": span * rng.uniform(0.01, 0.3)}
    return raw


def repeats(events: emva.EventLog) -> int:
    """Events of one kind logged twice at one instant."""
    return int(np.sum((np.diff(events.t) == 0.0) & (np.diff(events.code) == 0)))


def run(n: int, seed: int, seconds: float = math.inf, sets: frozenset[int] = frozenset(),
        dump: Path | None = None) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    if sets:
        n = min(n, max(sets))
    counts: dict[str, Counter] = {"simulate": Counter(), "keyon": Counter()}
    crashes: list[str] = []
    refused = same_instant = 0
    limit_r_below_1: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    done = 0
    while done < n and time.perf_counter() - t0 < seconds:
        raw = draw(rng)
        try:
            params = emva.params.validate(raw)
        except EmvaInputError:
            refused += 1
            continue
        done += 1
        lo, hi = params["plant.x_min"], params["plant.x_max"]
        x_init = float(rng.uniform(lo, hi))
        v_init = float(rng.normal(0.0, 2.0))
        mode = rng.choice(["kick", "no_kick", "open"])
        law = (emva.OPEN_LOOP if mode == "open"
               else emva.KeyOnLaw.from_params(params, kickoff=mode == "kick"))
        gain = _log_uniform(rng, 1e-3, SCHEMA["control"][0].hi)
        if sets and done not in sets:
            continue
        extra = {"mode": str(mode), "open_loop": mode == "open", "kick": mode == "kick",
                 "x_init": x_init, "v_init": v_init, "K": gain, "catch": True}
        for kind in ("simulate", "keyon"):
            try:
                if kind == "simulate":
                    traj = emva.simulate(params, law, x_init=x_init, v_init=v_init, t_end=0.2)
                else:
                    traj = emva.keyon(params, gain, catch=True).trajectory
            except Exception:  # a crash is what this script counts
                crashes.append(f"{kind} #{done}: {traceback.format_exc(limit=2)}")
                continue
            counts[kind][traj.status] += 1
            if repeats(traj.events):
                same_instant += 1
            if traj.status in LIMITS and params["impact.r"] < 1.0:
                case = {"i": done, "seed": seed, "kind": kind, "status": traj.status,
                        "t_final": traj.final["t"], "events": len(traj.events),
                        "extra": extra, "params": raw}
                limit_r_below_1.append(case)
                if dump is not None:
                    dump.mkdir(parents=True, exist_ok=True)
                    (dump / f"set_{done}_{kind}.json").write_text(
                        json.dumps(case, indent=1, default=float))
    return {"n": done, "seed": seed, "sets_run": sorted(sets) if sets else None,
            "refused_draws": refused,
            "status_counts": {k: dict(v) for k, v in counts.items()},
            "crashes": len(crashes), "crash_examples": crashes[:3],
            "same_instant_repeats": same_instant,
            "limit_statuses_r_below_1": len(limit_r_below_1),
            "limit_examples": limit_r_below_1,
            "seconds": time.perf_counter() - t0}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000, help="number of valid sets")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=math.inf,
                    help="stop drawing after this wall time (the count run is reported)")
    ap.add_argument("--sets", type=int, nargs="+", default=[],
                    help="run only these sets (numbered from 1 in the order drawn)")
    ap.add_argument("--dump", type=Path, default=None,
                    help="folder to write each limit case with r < 1 as JSON")
    ap.add_argument("--json", action="store_true", help="machine-readable output")
    args = ap.parse_args()
    res = run(args.n, args.seed, args.seconds, frozenset(args.sets), args.dump)
    if args.json:
        print(json.dumps(res, indent=2, default=float))
        return 0
    which = (f"sets {', '.join(map(str, res['sets_run']))} of {res['n']}" if res["sets_run"]
             else str(res["n"]))
    print(f"{which} random valid valves (seed {res['seed']}, {res['refused_draws']} draws "
          f"refused by the validation), {res['seconds']:.0f} s")
    for kind, c in res["status_counts"].items():
        print(f"  {kind:8s} " + ", ".join(f"{k} {v}" for k, v in sorted(c.items())))
    print(f"  crashes {res['crashes']}, runs with a same-instant repeat "
          f"{res['same_instant_repeats']}, limit statuses with r < 1 "
          f"{res['limit_statuses_r_below_1']}")
    for ex in res["crash_examples"]:
        print("  crash:", ex.strip().splitlines()[-1])
    for ex in res["limit_examples"]:
        print(f"  limit: set {ex['i']} {ex['kind']} {ex['status']} at t = "
              f"{ex['t_final']:.6g} s after {ex['events']} events, r = "
              f"{ex['params']['impact']['r']:.3g}, law {ex['params']['control']['law']}, "
              f"{ex['extra']['mode']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
