"""``emva synth``: bench records from a parameter set and a laser-sensor model."""

from __future__ import annotations

import numpy as np

from .._files import atomic_output
from ..errors import EmvaInputError
from ..identification import LaserSensor, default_gains, synth_free, synth_onset
from ._common import GAIN, SEED, add_param_args, params_from_args, print_json
from ._types import GainList, Number, OutputFile

# Samples of one record (rate x length, per gain): bounded to stay in memory.
MAX_RECORD = 10_000_000


def register(sub) -> None:
    p = sub.add_parser(
        "synth", help="synthesise free-response or onset-test data",
        description="Simulate a bench record with a laser-sensor model (sampling rate, "
        "Gaussian noise, quantisation, 0-10 mm range). --kind free: the valve released at rest "
        "from the closed stop at t = 0 after --t-pre s held closed. --kind onset: the loop "
        "u = K sgn(v) without kick-off switched on at t = 0 from rest at x0 + --offset, one run "
        "per gain.")
    add_param_args(p)
    p.add_argument("--kind", choices=("free", "onset"), default="free",
                   help="free response (default) or onset test")
    p.add_argument("--noise-std", type=Number("m", 0.0, 0.01), default=5e-6,
                   metavar="M", help="sensor noise standard deviation (m), default 5e-6")
    p.add_argument("--rate", type=Number("Hz", 0.0, 1e8, lo_open=True), default=50_000.0,
                   metavar="HZ", help="sampling rate (Hz), default 50000 (at most "
                   f"{MAX_RECORD:.0e} samples per record)")
    p.add_argument("--resolution", type=Number("m", 0.0, 0.01), default=1e-7,
                   metavar="M", help="quantisation step (m), default 1e-7; 0 for none")
    p.add_argument("--t-end", type=Number("s", 0.0, 10.0, lo_open=True), metavar="S",
                   help="record length after t = 0 (s); default 0.05 (free), 0.01 (onset)")
    p.add_argument("--t-pre", type=Number("s", 0.0, 10.0), default=2e-3, metavar="S",
                   help="pre-trigger samples at rest before t = 0 (s), default 0.002")
    p.add_argument("--gains", type=GainList(GAIN), metavar="LIST",
                   help="onset gains (N): K1,K2,... or start:stop:step (at most 1000); "
                   "default 0.6 to 1.4 times the set's Fs in steps of 2 %%")
    p.add_argument("--offset", type=Number("m", -0.01, 0.01), metavar="M",
                   help="onset rest position minus x0 (m), default 1e-5; must not be 0")
    p.add_argument("--seed", type=SEED, default=0, help="noise seed")
    p.add_argument("--out", required=True, metavar="DATA.csv", type=OutputFile((".csv",)),
                   help="CSV file to write")
    p.add_argument("--json", action="store_true", help="print a summary as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.kind == "free":
        for flag, value in (("--gains", args.gains), ("--offset", args.offset)):
            if value is not None:
                raise EmvaInputError(f"{flag} applies to --kind onset only: drop it or give "
                                     f"--kind onset")
    t_end = args.t_end or (0.05 if args.kind == "free" else 0.01)
    n = args.rate * (t_end + args.t_pre)
    if n > MAX_RECORD:
        raise EmvaInputError(f"--rate {args.rate:g} Hz over {t_end + args.t_pre:g} s gives "
                             f"{n:.3g} samples per record; at most {MAX_RECORD:.0e}")
    out = args.out
    offset = 10e-6 if args.offset is None else args.offset
    params = params_from_args(args)
    sensor = LaserSensor(rate=args.rate, noise_std=args.noise_std, resolution=args.resolution)
    if args.kind == "free":
        rec = synth_free(params, sensor=sensor, t_end=t_end, t_pre=args.t_pre, seed=args.seed)
        summary = {"kind": "free", "samples": int(rec.t.size)}
    else:
        gains = args.gains if args.gains is not None else default_gains(params)
        rec = synth_onset(params, gains, offset=offset, sensor=sensor, t_pre=args.t_pre,
                          t_end=t_end, seed=args.seed)
        moved = [r.K for r in rec.runs if np.ptp(r.x) > 10 * max(args.noise_std, 1e-6)]
        summary = {"kind": "onset", "runs": len(rec.runs),
                   "samples": int(sum(r.t.size for r in rec.runs)),
                   "first_gain_that_starts": min(moved) if moved else None}
    with atomic_output(out) as tmp:
        rec.to_csv(tmp)
    summary.update({"out": str(out), "params": params.source, "noise_std": args.noise_std,
                    "rate": args.rate, "seed": args.seed})
    if args.json:
        print_json(summary)
    else:
        print(", ".join(f"{k} {v}" for k, v in summary.items()))
    return 0
