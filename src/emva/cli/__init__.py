"""The ``emva`` command line. It only parses, calls the public API and writes.

Each subcommand lives in its own module here and exposes ``register(sub)``,
which adds its parser and sets ``func``; modules are discovered at start.
Bad input of any kind ends with one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from ..errors import EmvaInputError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line and exit status 2, like every other bad input."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="emva",
        description="Key-on control of double-magnet electromechanical valve actuators.")
    parser.add_argument("--version", action="version", version="emva 0.1.0")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.func(args)
    except EmvaInputError as exc:
        print(f"emva: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("emva: interrupted", file=sys.stderr)
        return 130
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
