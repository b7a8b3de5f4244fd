"""Options every computing command shares, and output helpers."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import EmvaInputError
from ..params import Params, load_params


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
