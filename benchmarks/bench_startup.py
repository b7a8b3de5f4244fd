"""Benchmark: how long a user waits for the command line to start.

Each command runs in a fresh interpreter, as a user runs it; the plain
reference is ``python -c "import numpy"`` timed in the same run, so a loaded
machine shows in both. Medians of repeated runs:

* ``import numpy``: the reference;
* ``import emva``: the package alone (no kernel is compiled or loaded);
* ``emva --help`` and ``emva params show``: neither Numba nor SciPy loads
  (goal < 0.5 s for ``params show``);
* ``emva simulate --t-end 0.01``: a first run fills Numba's disk cache (it is
  excluded), the timed ones load the kernel from it (goal < 1.0 s warm).

    python benchmarks/bench_startup.py [--json] [--repeats N]

The goals are reported, not enforced: the numbers depend on the machine and
its load.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from typing import Any

GOALS = {"emva params show": 0.5, "emva simulate --t-end 0.01": 1.0}


def _emva() -> list[str]:
    """The installed command, or the module run by this interpreter."""
    exe = shutil.which("emva", path=os.path.dirname(sys.executable))
    return [exe] if exe else [sys.executable, "-c", "import sys; from emva.cli import main; "
                                                    "sys.exit(main())"]


COMMANDS: dict[str, list[str]] = {
    "import numpy": [sys.executable, "-c", "import numpy"],
    "import emva": [sys.executable, "-c", "import emva"],
    "emva --help": [*_emva(), "--help"],
    "emva params show": [*_emva(), "params", "show"],
    "emva simulate --t-end 0.01": [*_emva(), "simulate", "--t-end", "0.01", "--json"],
}


def _wall(argv: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def run(repeats: int = 7) -> dict[str, Any]:
    first = _wall(COMMANDS["emva simulate --t-end 0.01"])  # fills the cache if it is cold
    rows = {}
    for name, argv in COMMANDS.items():
        times = [_wall(argv) for _ in range(repeats)]
        rows[name] = {"median_s": statistics.median(times), "min_s": min(times)}
    ref = rows["import numpy"]["median_s"]
    for name, row in rows.items():
        row["ratio_to_numpy"] = row["median_s"] / ref
        if name in GOALS:
            row["goal_s"] = GOALS[name]
            row["goal_met"] = row["median_s"] < GOALS[name]
    return {"repeats": repeats, "first_simulate_s": first, "commands": rows,
            "cpus": os.cpu_count(), "load": os.getloadavg()[0]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="machine-readable output")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    res = run(args.repeats)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"command start-up, median of {res['repeats']} fresh interpreters "
          f"({res['cpus']} CPUs, load {res['load']:.2f}); first simulate "
          f"{res['first_simulate_s']:.2f} s (cache fill if cold, excluded)")
    for name, row in res["commands"].items():
        goal = ""
        if "goal_s" in row:
            goal = f"  goal < {row['goal_s']:.1f} s: {'met' if row['goal_met'] else 'NOT met'}"
        print(f"  {name:28s} {row['median_s']:7.3f} s  x{row['ratio_to_numpy']:5.2f} of "
              f"import numpy{goal}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
