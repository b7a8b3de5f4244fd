"""``emva synth``: bench records from a parameter set and a laser-sensor model."""

from __future__ import annotations

import argparse

import numpy as np

from ..errors import EmvaInputError
from ..identification import LaserSensor, default_gains, synth_free, synth_onset
from ._common import (
    add_param_args,
    check_output_path,
    finite_float,
    params_from_args,
    positive_float,
    print_json,
)


def _gains(text: str) -> np.ndarray:
    """``"10,12,14"`` or ``"10:20:0.5"`` (start, stop inclusive, step)."""
    try:
        if ":" in text:
            a, b, c = (float(s) for s in text.split(":"))
            if c <= 0 or b < a:
                raise ValueError
            return np.round(np.arange(a, b + 0.5 * c, c), 9)
        return np.array([float(s) for s in text.split(",") if s.strip()])
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected K1,K2,... or "
                                         f"start:stop:step in N") from None


def register(sub) -> None:
    p = sub.add_parser(
        "synth", help="synthesise free-response or onset-test data",
        description="Simulate a bench record with a laser-sensor model (sampling rate, "
        "Gaussian noise, quantisation, 0-10 mm range). --kind free: the valve released at rest "
        "from the closed stop at t = 0 after --t-pre s held closed. --kind onset: the loop "
        "u = K sgn(v) without kick-off switched on at t = 0 from rest at x0 + --offset, one run "
        "per gain.")
    add_param_args(p)
    p.add_argument("--kind", choices=("free", "onset"), default="free")
    p.add_argument("--noise-std", type=positive_float("--noise-std"), default=5e-6,
                   metavar="M", help="sensor noise standard deviation (m), default 5e-6")
    p.add_argument("--rate", type=positive_float("--rate"), default=50_000.0, metavar="HZ",
                   help="sampling rate (Hz), default 50000")
    p.add_argument("--resolution", type=positive_float("--resolution"), default=1e-7,
                   metavar="M", help="quantisation step (m), default 1e-7; 0 for none")
    p.add_argument("--t-end", type=positive_float("--t-end"), metavar="S",
                   help="record length after t = 0 (s); default 0.05 (free), 0.01 (onset)")
    p.add_argument("--t-pre", type=positive_float("--t-pre"), default=2e-3, metavar="S",
                   help="pre-trigger samples at rest before t = 0 (s), default 0.002")
    p.add_argument("--gains", type=_gains, metavar="LIST",
                   help="onset gains (N): K1,K2,... or start:stop:step; default 0.6 to 1.4 "
                   "times the set's Fs in steps of 2 %%")
    p.add_argument("--offset", type=finite_float("--offset"), default=10e-6, metavar="M",
                   help="onset rest position minus x0 (m), default 1e-5; must not be 0")
    p.add_argument("--seed", type=int, default=0, help="noise seed")
    p.add_argument("--out", required=True, metavar="DATA.csv", help="CSV file to write")
    p.add_argument("--json", action="store_true", help="print a summary as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)
    out = check_output_path(args.out, (".csv",), "--out")
    if args.rate <= 0:
        raise EmvaInputError("--rate: expected a sampling rate > 0 Hz")
    sensor = LaserSensor(rate=args.rate, noise_std=args.noise_std, resolution=args.resolution)
    if args.kind == "free":
        rec = synth_free(params, sensor=sensor, t_end=args.t_end or 0.05, t_pre=args.t_pre,
                         seed=args.seed)
        summary = {"kind": "free", "samples": int(rec.t.size)}
    else:
        gains = args.gains if args.gains is not None else default_gains(params)
        rec = synth_onset(params, gains, offset=args.offset, sensor=sensor, t_pre=args.t_pre,
                          t_end=args.t_end or 0.01, seed=args.seed)
        moved = [r.K for r in rec.runs if np.ptp(r.x) > 10 * max(args.noise_std, 1e-6)]
        summary = {"kind": "onset", "runs": len(rec.runs),
                   "samples": int(sum(r.t.size for r in rec.runs)),
                   "first_gain_that_starts": min(moved) if moved else None}
    rec.to_csv(out)
    summary.update({"out": str(out), "params": params.source, "noise_std": args.noise_std,
                    "rate": args.rate, "seed": args.seed})
    if args.json:
        print_json(summary)
    else:
        print(", ".join(f"{k} {v}" for k, v in summary.items()))
    return 0
