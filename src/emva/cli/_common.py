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

if TYPE_CHECKING:
    from ..runner import Runner


def add_param_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("parameters")
    src = g.add_mutually_exclusive_group()
    src.add_argument("--preset", metavar="NAME", help="shipped parameter set "
                     "(default dibernardo2012; see `emva params list`)")
    src.add_argument("--params", metavar="FILE", help="parameter file (TOML, SI units)")
    g.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                   dest="overrides", help="override one value, e.g. --set friction.Fc=3.5 "
                   "(repeatable)")


def add_output_args(p: argparse.ArgumentParser, plot: bool = True) -> None:
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    if plot:
        p.add_argument("--plot", metavar="FILE", help="write the figure (PNG, SVG or PDF)")


def positive_int(name: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: expected a whole number, got {text!r}") \
                from None
        if value < 1:
            raise argparse.ArgumentTypeError(f"expected at least 1, got {value}")
        return value
    return parse


def add_run_args(p: argparse.ArgumentParser, *, scheduler: bool = True) -> None:
    """``--workers``, ``--scheduler`` and ``--quiet``: where the tasks run and
    whether progress is shown on stderr."""
    g = p.add_argument_group("running")
    g.add_argument("--workers", type=positive_int("--workers"), metavar="N",
                   help="local processes (default: every core; 1 runs in this process)")
    if scheduler:
        g.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the tasks on a dask.distributed cluster, e.g. "
                       "tcp://host:8786 (checked before any work)")
    g.add_argument("--quiet", action="store_true",
                   help="no progress on stderr (a live line on a terminal, stage lines "
                   "otherwise)")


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


def check_output_path(path: str | None, suffixes: tuple[str, ...], what: str) -> Path | None:
    """Refuse an unusable output path before any work starts."""
    if path is None:
        return None
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise EmvaInputError(f"{what} {path}: expected a file ending in {', '.join(suffixes)}")
    if not p.parent.exists():
        raise EmvaInputError(f"{what} {path}: folder {p.parent} does not exist")
    return p


PLOT_SUFFIXES = (".png", ".svg", ".pdf")


def positive_float(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: expected a number, got {text!r}") from None
        if not math.isfinite(value) or value < 0:
            raise argparse.ArgumentTypeError(f"{name}: expected a finite number >= 0")
        return value
    return parse


def finite_float(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: expected a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{name}: expected a finite number")
        return value
    return parse
