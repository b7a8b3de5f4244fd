"""The ``emva`` command line. It only parses, calls the public API and writes.

Each subcommand lives in its own module here and exposes ``register(sub)``,
which adds its parser and sets ``func``; modules are discovered at start.
Bad input of any kind ends with one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import pkgutil
import signal
import sys
from pathlib import Path

from ..errors import EmvaInputError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line and exit status 2, like every other bad input."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _command_names() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))


def _summary(name: str) -> str | None:
    """The ``help=`` a subcommand module gives its parser, read from its source (no import)."""
    spec = importlib.util.find_spec(f"{__name__}.{name}")
    if spec is None or spec.origin is None:
        return None
    tree = ast.parse(Path(spec.origin).read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr == "add_parser" and node.args
                and isinstance(node.args[0], ast.Constant) and node.args[0].value == name):
            for kw in node.keywords:
                if kw.arg == "help" and isinstance(kw.value, ast.Constant):
                    return str(kw.value.value)
    return None


def build_parser(only: str | None = None, *, listing: bool = False) -> argparse.ArgumentParser:
    """The parser; with ``only``, just that subcommand is imported (fast start); with
    ``listing``, no subcommand is imported: each is listed with its help line."""
    parser = _Parser(
        prog="emva",
        description="Key-on control of double-magnet electromechanical valve actuators.")
    parser.add_argument("--version", action="version", version="emva 0.1.0")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in _command_names():
        if only is not None and name != only:
            continue
        if listing:
            sub.add_parser(name, help=_summary(name))
        else:
            importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt:
        # the runner has stopped its workers; a second Ctrl-C must not break
        # the exit (atexit handlers still run)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        print("emva: interrupted", file=sys.stderr)
        return 130


def _main(argv: list[str] | None) -> int:
    args_in = sys.argv[1:] if argv is None else list(argv)
    # the first word names the subcommand: import only its module
    first = next((a for a in args_in if not a.startswith("-")), None)
    if first in _command_names():
        parser = build_parser(first)
    else:
        # no subcommand named (--help, --version, a typo): list them without importing any
        parser = build_parser(listing=True)
    args = parser.parse_args(args_in)
    try:
        code = args.func(args)
    except EmvaInputError as exc:
        print(f"emva: error: {exc}", file=sys.stderr)
        return 2
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
