"""Benchmark: cost of the digital loop relative to the ideal one.

The same manoeuvre, the preset's key-on at ``K = 22`` N from rest at ``x0``
with its kick-off, for a fixed ``T_END`` (no target, no catch, so both run
the same span), by:

* ``ideal``: :func:`emva.simulate`, the continuous law;
* ``digital_sampling``: :func:`emva.digital.simulate_digital` with the ideal
  chain (no noise, no lag, ideal actuation): the cost of the 70 us sample
  instants alone;
* ``digital``: the full chain of the preset (noise, sensor lag, estimator,
  hysteresis coils at 12 V): the cost of the bench.

The first call of each (compilation or cache load) is excluded; medians of
repeated runs are reported with the ratios to ``ideal``.

    python benchmarks/bench_digital.py [--json] [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable
from typing import Any

import emva
from emva.digital import DigitalChain, simulate_digital

T_END = 0.1
GAIN = 22.0


def _median(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    fn()  # compile or load the cache
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def run(repeats: int = 30) -> dict[str, Any]:
    params = emva.load_params(preset="dibernardo2012")
    law = emva.KeyOnLaw.from_params(params).with_gain(GAIN)
    ts = params["sensor.sample_period"]
    cases: dict[str, Callable[[], Any]] = {
        "ideal": lambda: emva.simulate(params, law, t_end=T_END),
        "digital_sampling": lambda: simulate_digital(
            params, law, chain=DigitalChain.ideal(ts, params), t_end=T_END),
        "digital": lambda: simulate_digital(params, law, t_end=T_END),
    }
    out: dict[str, Any] = {"t_end": T_END, "K": GAIN, "sample_period": ts, "repeats": repeats}
    for name, fn in cases.items():
        seconds, traj = _median(fn, repeats)
        stats = dict(traj.stats)
        out[name] = {"seconds": seconds, "status": traj.status, **stats}
    base = out["ideal"]["seconds"]
    for name in ("digital_sampling", "digital"):
        out[name]["ratio_to_ideal"] = out[name]["seconds"] / base
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeats", type=int, default=30)
    args = ap.parse_args()
    res = run(args.repeats)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"key-on at K = {res['K']:g} N over {res['t_end'] * 1e3:g} ms, "
          f"Ts = {res['sample_period'] * 1e6:g} us, median of {res['repeats']} runs")
    for name in ("ideal", "digital_sampling", "digital"):
        r = res[name]
        ratio = f"  x{r['ratio_to_ideal']:.1f}" if "ratio_to_ideal" in r else ""
        print(f"  {name:<17} {r['seconds'] * 1e3:8.3f} ms  {r['steps']:6d} steps "
              f"{r['events']:5d} events{ratio}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
