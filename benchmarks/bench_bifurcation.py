"""Benchmark: the full brute-force bifurcation diagram.

Forward and backward sweeps of the preset at ``Imax = 18`` A, ``K`` from 0 to
30 N in steps of 0.05 N (2 x 601 = 1,202 runs), each run a 0.3 s transient
plus the window for 40 Poincaré points (:class:`emva.bifurcation.SweepOptions`
defaults), compiled simulator, chains on the local cores
(:class:`emva.runner.LocalRunner`). Reported: the wall time of the whole
diagram (median of ``--repeats``), the same serially, and the compile/cache-load
time of the first call (excluded from both).

The ratio to the plain reference simulator (``reference_sim.py``, scipy
``solve_ivp`` per smooth segment) is measured on a subset of the same runs:
every ``--stride``-th gain of each chain, started from the state the compiled
chain reached there (so both simulators do exactly the same runs); their last
Poincaré point must agree to 1e-7 m.

    python benchmarks/bench_bifurcation.py [--json] [--repeats N] [--stride N]

The whole command ``emva bifurcation --imax 18`` (sweeps and landmarks) is
timed too, warm (median of ``--repeats`` runs of the command, each a fresh
process), with where the time goes in-process: the return-map analysis
(branch, landmarks, separatrix, equilibrium checks), the describing-function
estimate, each sweep chain, and the import of the command. Its plain
reference is the describing-function estimate through python-control's
``describing_function_response`` at the same 40 gains (what the analysis
did before its closed form): the ratio is printed.

Exit status 0 when the subset agrees, 1 otherwise. The goal (under 5 s on
2 cores) is reported, not enforced: the machine may be shared and loaded.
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

from reference_sim import simulate_reference  # noqa: E402

import emva  # noqa: E402
from emva.bifurcation import SweepOptions, sweep  # noqa: E402
from emva.bifurcation._model import gain_law  # noqa: E402
from emva.bifurcation.equilibria import equilibrium_set  # noqa: E402
from emva.runner import LocalRunner, SerialRunner  # noqa: E402

GOAL_SECONDS = 5.0
X_TOL = 1e-7


def _timed(fn) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def _chain_inputs(params, opts: SweepOptions, direction: str) -> list[tuple[float, float, float]]:
    """``(K, x_init, v_init)`` of every run of one chain, as :func:`run_chain` does it."""
    plant = emva.Plant.from_params(params)
    t_end = opts.transient + opts.window(params)
    x, v = (params.x0, 0.0) if direction == "forward" else opts.backward_start
    runs = []
    for K in opts.gains(direction):
        K = float(K)
        if v == 0.0:
            eq = equilibrium_set(params, K, plant=plant)
            if not eq.stable and x == eq.unstable:
                x += opts.perturbation
        runs.append((K, x, v))
        traj = emva.simulate(params, gain_law(K), x_init=x, v_init=v, t_end=t_end, plant=plant,
                             options=emva.SimulationOptions(max_events=20_000))
        x, v = traj.final["x"], traj.final["v"]
    return runs


def _last_point(events, kinds=("turn", "impact", "stick")) -> float:
    chosen = [e for e in events if e[0] in kinds]
    return chosen[-1][1] if chosen else float("nan")


def run(repeats: int = 3, stride: int = 50, workers: int = 2) -> dict[str, Any]:
    params = emva.load_params()
    opts = SweepOptions()  # 0..30 N, dk 0.05, 0.3 s transient, 40 samples
    t_compile, _ = _timed(lambda: emva.simulate(params, gain_law(10.0), x_init=1e-3,
                                                t_end=0.01))
    walls = []
    for _ in range(repeats):
        with LocalRunner(workers) as runner:
            wall, result = _timed(lambda runner=runner: sweep(params, options=opts,
                                                              runner=runner))
        walls.append(wall)
    serial, _ = _timed(lambda: sweep(params, options=opts, runner=SerialRunner()))
    runs = result.runs
    t_end = opts.transient + opts.window(params)

    # the same runs by both simulators on a subset
    subset = []
    for direction in ("forward", "backward"):
        subset += _chain_inputs(params, opts, direction)[::stride]
    t_fast, t_ref, worst = 0.0, 0.0, 0.0
    plant = emva.Plant.from_params(params)
    for K, x, v in subset:
        law = gain_law(K)
        dt, fast = _timed(lambda law=law, x=x, v=v: emva.simulate(
            params, law, x_init=x, v_init=v, t_end=t_end, plant=plant,
            options=emva.SimulationOptions(max_events=20_000)))
        t_fast += dt
        dt, ref = _timed(lambda law=law, x=x, v=v: simulate_reference(
            params, law, x_init=x, v_init=v, t_end=t_end))
        t_ref += dt
        a = _last_point(list(zip(fast.events.kind, fast.events.x, strict=True)))
        b = _last_point([(e.kind, e.x) for e in ref.events])
        if a == a or b == b:
            worst = max(worst, float(abs(a - b)))
    return {
        "runs": runs,
        "points": len(result.table),
        "cores": os.cpu_count(),
        "workers": workers,
        "wall_seconds_median": statistics.median(walls),
        "wall_seconds_all": walls,
        "serial_seconds": serial,
        "compile_or_cache_load_seconds": t_compile,
        "per_run_ms_serial": 1e3 * serial / runs,
        "goal_seconds": GOAL_SECONDS,
        "goal_met": statistics.median(walls) < GOAL_SECONDS,
        "reference_subset_runs": len(subset),
        "reference_seconds": t_ref,
        "compiled_seconds_on_subset": t_fast,
        "speed_ratio_vs_reference": t_ref / t_fast,
        "reference_full_diagram_estimate_seconds": t_ref / len(subset) * runs,
        "last_point_max_difference_m": worst,
        "agree": bool(worst < X_TOL),
    }


def _describing_reference(params, gains) -> int:
    """The estimate's crossings through python-control's Nyquist intersections."""
    import control as ct
    import numpy as np

    from emva.bifurcation import KeyOnFrictionNonlinearity, plant_transfer_function

    H = plant_transfer_function(params)
    w0 = (params["plant.k"] / params["plant.m"]) ** 0.5
    span = params["plant.x_max"] - params["plant.x_min"]
    V = np.geomspace(1e-9 * w0 * span, 1.5 * w0 * span, 240)
    found = 0
    for K in gains:
        nl = KeyOnFrictionNonlinearity.from_params(params, float(K))
        resp = ct.describing_function_response(H, nl, V, omega=w0 * np.linspace(0.9, 1.1, 41),
                                               refine=False, warn_nyquist=False)
        found += len(resp.intersections or [])
    return found


def run_command(repeats: int = 3, workers: int = 2) -> dict[str, Any]:
    """``emva bifurcation --imax 18``: wall of the command and where the time goes."""
    import subprocess

    import numpy as np

    from emva.bifurcation import OrbitOptions, analyse_orbits, describing_function_estimate
    from emva.bifurcation.sweep import run_chain

    params = emva.load_params()
    code = ("import sys; from emva.cli import main; sys.exit(main(sys.argv[1:]))")
    cmd = [sys.executable, "-c", code, "bifurcation", "--imax", "18", "--workers", str(workers)]
    subprocess.run(cmd, check=True, capture_output=True)  # warm the caches
    import resource

    def children_cpu() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    def cpu_timed(fn) -> float:
        c0 = time.process_time()
        fn()
        return time.process_time() - c0

    walls, cpus = [], []
    for _ in range(repeats):
        c0 = children_cpu()
        t, _ = _timed(lambda: subprocess.run(cmd, check=True, capture_output=True))
        walls.append(t)
        cpus.append(children_cpu() - c0)
    c0 = children_cpu()
    subprocess.run([sys.executable, "-c", "import emva.cli.bifurcation"], check=True)
    imp = children_cpu() - c0
    analyse_orbits(params)
    t_orbits = cpu_timed(lambda: analyse_orbits(params, OrbitOptions()))
    gains = np.linspace(0.0, 30.0, 40)
    t_df = cpu_timed(lambda: describing_function_estimate(params, gains))
    t_df_ref = cpu_timed(lambda: _describing_reference(params, gains))
    chains = {d: cpu_timed(lambda d=d: run_chain(params, d, SweepOptions()))
              for d in ("forward", "backward")}
    wall = statistics.median(walls)
    # on idle cores the command takes its start plus the busier worker's share
    idle = imp + max(t_orbits + chains["forward"], chains["backward"])
    return {"command": "emva " + " ".join(cmd[3:]), "command_wall_median": wall,
            "command_walls": walls, "command_cpu_seconds_median": statistics.median(cpus),
            "goal_seconds": GOAL_SECONDS, "goal_met": wall < GOAL_SECONDS,
            "idle_machine_estimate_seconds": idle,
            "import_and_start_cpu_seconds": imp,
            "orbits_cpu_seconds": t_orbits, "describing_cpu_seconds": t_df,
            "describing_reference_cpu_seconds": t_df_ref,
            "describing_speed_ratio": t_df_ref / t_df,
            "chain_cpu_seconds": chains}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--stride", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    out = run(args.repeats, args.stride, args.workers)
    out["command"] = run_command(args.repeats, args.workers)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        c = out["command"]
        print(f"{c['command']}: {c['command_wall_median']:.2f} s warm, median of "
              f"{len(c['command_walls'])} (goal < {GOAL_SECONDS:g} s: "
              f"{'met' if c['goal_met'] else 'NOT met'}); {c['command_cpu_seconds_median']:.2f} "
              f"s of CPU; on idle cores about {c['idle_machine_estimate_seconds']:.2f} s")
        print(f"  where the CPU goes: start and imports {c['import_and_start_cpu_seconds']:.2f} "
              f"s; return-map analysis {c['orbits_cpu_seconds']:.2f} s (its describing-function "
              f"estimate {c['describing_cpu_seconds']:.3f} s, by python-control's Nyquist "
              f"intersections {c['describing_reference_cpu_seconds']:.2f} s: "
              f"{c['describing_speed_ratio']:.0f}x); sweep chains "
              + ", ".join(f"{k} {v:.2f} s" for k, v in c["chain_cpu_seconds"].items())
              + " (beside the analysis on the workers)")
        print(f"full diagram: {out['runs']} runs, {out['points']} Poincaré points")
        print(f"  wall on {out['workers']} workers: {out['wall_seconds_median']:.2f} s median "
              f"(goal < {GOAL_SECONDS:g} s: {'met' if out['goal_met'] else 'NOT met'})")
        print(f"  serial: {out['serial_seconds']:.2f} s ({out['per_run_ms_serial']:.2f} ms/run); "
              f"first call (compile/cache) {out['compile_or_cache_load_seconds']:.2f} s")
        print(f"  reference simulator on {out['reference_subset_runs']} of the runs: "
              f"{out['reference_seconds']:.1f} s vs {out['compiled_seconds_on_subset']:.3f} s "
              f"compiled: {out['speed_ratio_vs_reference']:.0f}x; full diagram by the "
              f"reference ~{out['reference_full_diagram_estimate_seconds'] / 60:.0f} min")
        print(f"  last Poincaré point, max difference: "
              f"{out['last_point_max_difference_m']:.2e} m")
    return 0 if out["agree"] else 1


if __name__ == "__main__":
    sys.exit(main())
