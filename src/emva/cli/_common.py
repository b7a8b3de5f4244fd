"""Options every computing command shares, and output helpers."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import EmvaInputError
from ..params import Params, load_params
from ._types import Address, Count, InputFile, Number, OutputFile, Override, Text

if TYPE_CHECKING:
    from ..runner import Runner


def add_param_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("parameters")
    src = g.add_mutually_exclusive_group()
    src.add_argument("--preset", metavar="NAME", type=Text("a preset name"),
                     help="shipped parameter set (default dibernardo2012; see `emva params "
                     "list`)")
    src.add_argument("--params", metavar="FILE", type=InputFile("a parameter file"),
                     help="parameter file (TOML, SI units)")
    g.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                   dest="overrides", type=Override(),
                   help="override one value, e.g. --set friction.Fc=3.5 (repeatable)")


def add_output_args(p: argparse.ArgumentParser, plot: bool = True) -> None:
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    if plot:
        p.add_argument("--plot", metavar="FILE", type=OutputFile(PLOT_SUFFIXES),
                       help="write the figure (PNG, SVG or PDF)")


# The parallel options, defined once for every command that runs work in parallel.
WORKERS = Count(1, 1024, "processes")
SCHEDULER = Address()


def add_run_args(p: argparse.ArgumentParser, *, scheduler: bool = True,
                 default_workers: int | None = None) -> None:
    """``--workers``, ``--scheduler`` and ``--quiet``: where the tasks run and
    whether progress is shown on stderr."""
    g = p.add_argument_group("running")
    g.add_argument("--workers", type=WORKERS, metavar="N", default=default_workers,
                   help="local processes (default: "
                   + ("every core" if default_workers is None else str(default_workers))
                   + "; 1 runs in this process)")
    if scheduler:
        g.add_argument("--scheduler", metavar="ADDRESS", type=SCHEDULER,
                       help="run the tasks on a dask.distributed cluster, e.g. "
                       "tcp://host:8786 (checked before any work)")
    g.add_argument("--quiet", action="store_true",
                   help="no progress on stderr (a live line on a terminal, stage lines "
                   "otherwise)")


add_parallel_args = add_run_args  # the former name


def runner_from_args(args: argparse.Namespace) -> Runner:
    """The runner the options ask for, with its progress reporter; a bad
    scheduler address is refused here, before any work."""
    from ..progress import Progress
    from ..runner import make_runner

    scheduler = getattr(args, "scheduler", None)
    try:
        return make_runner(args.workers, scheduler, progress=Progress(quiet=args.quiet))
    except EmvaInputError as exc:
        if scheduler:
            raise EmvaInputError(f"--{exc}") from None
        raise


def with_timings(obj: Any, runner: Runner) -> Any:
    """A command's JSON with the stage times (s) under ``timings`` (in each
    row when the JSON is a list)."""
    timings = {k: round(v, 4) for k, v in runner.timings.items()}
    if isinstance(obj, dict):
        return obj | {"timings": timings}
    return [row | {"timings": timings} for row in obj]


def params_from_args(args: argparse.Namespace) -> Params:
    return load_params(args.params, preset=args.preset, overrides=args.overrides)


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        return _clean(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def print_json(obj: Any) -> None:
    json.dump(_clean(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")


PLOT_SUFFIXES = (".png", ".svg", ".pdf")

# Domains shared by several commands (one definition each).
# Gains of the key-on law: several times the largest coil force at mid-stroke of a
# typical valve (the paper works in 0-30 N); beyond it the law only saturates.
GAIN = Number("N", 0.0, 200.0)
CURRENT = Number("A", 0.0, 1000.0, lo_open=True)
FRACTION = Number("", 0.0, 1.0, lo_open=True, hi_open=True)
SEED = Count(0, 2**32 - 1, "seed")


# -- older helpers, kept for command modules written against them ----------
def positive_float(name: str) -> Number:
    """A finite number >= 0 (no unit); prefer a :class:`Number` with its range and unit."""
    return Number("", 0.0, 1e12)


def finite_float(name: str) -> Number:
    """A finite number; prefer a :class:`Number` with its range and unit."""
    return Number("", -1e12, 1e12)


def positive_int(name: str) -> Count:
    """A whole number >= 1; prefer a :class:`Count` with its bound and what it counts."""
    return Count(1, 10**9)


def check_output_path(path: str | Path | None, suffixes: tuple[str, ...],
                      what: str) -> Path | None:
    """Refuse an unusable output path before any work starts (prefer an
    :class:`OutputFile` option type, which does this while parsing)."""
    if path is None:
        return None
    try:
        return OutputFile(suffixes)(str(path))
    except argparse.ArgumentTypeError as exc:
        raise EmvaInputError(f"{what}: {exc}") from None
