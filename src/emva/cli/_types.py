"""The kinds of value a command-line option takes, each checked in one place.

Every option that takes a value has one of these as its ``type`` (or a fixed
``choices`` list), so argparse refuses a bad value while parsing, before any
parameter file is read or any work starts, with one line naming the option
and what is allowed. Each kind states its domain (range and unit, count
bound, accepted suffixes), and ``tests/test_cli_options.py`` derives the bad
values of every option of every subcommand from it.

Checks that involve several options (a gain grid's size, contradictions) are
the helpers at the end, called first thing in a command's ``run``.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import EmvaInputError

__all__ = [
    "MAX_GAINS",
    "Address",
    "AtMost",
    "Count",
    "GainList",
    "HelpFormatter",
    "InputFile",
    "NameList",
    "Number",
    "OutputFile",
    "OutputFolder",
    "Override",
    "Text",
    "grid_size",
    "refuse_together",
]

# The largest gain grid one sweep or scan may ask for. A run costs about a
# millisecond per gain and direction, so this bounds a sweep to minutes.
MAX_GAINS = 20_000


def _fmt(x: float) -> str:
    return f"{x:g}"


def _bad(message: str) -> argparse.ArgumentTypeError:
    return argparse.ArgumentTypeError(message)


@dataclass(frozen=True)
class Number:
    """A finite real number in ``[lo, hi]`` (either end open), in ``unit``."""

    unit: str
    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False

    def __post_init__(self) -> None:
        assert math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi

    @property
    def domain(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        return (f"{'(' if self.lo_open else '['}{_fmt(self.lo)}, {_fmt(self.hi)}"
                f"{')' if self.hi_open else ']'}{unit}")

    def admits(self, value: float) -> bool:
        above = value > self.lo if self.lo_open else value >= self.lo
        below = value < self.hi if self.hi_open else value <= self.hi
        return math.isfinite(value) and above and below

    def __call__(self, text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise _bad(f"expected a number in {self.domain}, got {text!r}") from None
        if not self.admits(value):
            raise _bad(f"{text} is outside {self.domain}")
        return value


@dataclass(frozen=True)
class Count:
    """A whole number in ``[lo, hi]``; ``1e3`` is read as 1000, ``2.5`` is refused."""

    lo: int
    hi: int
    what: str = ""
    odd: bool = False

    @property
    def domain(self) -> str:
        what = f" of {self.what}" if self.what else ""
        return f"{'an odd' if self.odd else 'a'} whole number{what} in [{self.lo}, {self.hi}]"

    def __call__(self, text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            try:
                real = float(text)
            except ValueError:
                raise _bad(f"expected {self.domain}, got {text!r}") from None
            if not (math.isfinite(real) and real.is_integer()):
                raise _bad(f"expected {self.domain}, got {text!r}") from None
            value = int(real)
        if not self.lo <= value <= self.hi or (self.odd and value % 2 == 0):
            raise _bad(f"{text}: expected {self.domain}")
        return value


@dataclass(frozen=True)
class Text:
    """A non-empty word or phrase (a preset name, a parameter name...)."""

    what: str

    def __call__(self, text: str) -> str:
        if not text.strip():
            raise _bad(f"expected {self.what}, got an empty value")
        return text.strip()


@dataclass(frozen=True)
class NameList:
    """Comma-separated names, none empty: ``Fc,Fs,b``."""

    what: str

    def __call__(self, text: str) -> str:
        names = [n.strip() for n in text.split(",")]
        if not text.strip() or not all(names):
            raise _bad(f"expected comma-separated {self.what} (e.g. Fc,b), got {text!r}")
        return ",".join(names)


@dataclass(frozen=True)
class Override:
    """``section.key=value``; the value itself is checked against the schema at load."""

    def __call__(self, text: str) -> str:
        key, eq, _ = text.partition("=")
        if not eq or key.strip().count(".") != 1 or not all(key.strip().split(".")):
            raise _bad(f"expected section.key=value, e.g. friction.Fc=3.5, got {text!r}")
        return text


@dataclass(frozen=True)
class GainList:
    """Gains in N: ``10,12,14`` or ``start:stop:step`` (stop included), each in ``gain``."""

    gain: Number
    max_items: int = 1000

    def __call__(self, text: str):
        import numpy as np

        form = "K1,K2,... or start:stop:step"
        try:
            if ":" in text:
                a, b, c = (float(s) for s in text.split(":"))
                if not all(math.isfinite(v) for v in (a, b, c)) or c <= 0 or b < a:
                    raise ValueError
                n = math.floor((b - a) / c + 0.5) + 1
                if n > self.max_items:
                    raise _bad(f"{text} gives {n} gains; at most {self.max_items} (raise the "
                               f"step)")
                values = np.round(np.arange(a, b + 0.5 * c, c), 9)
            else:
                values = np.array([float(s) for s in text.split(",")])
        except ValueError:
            raise _bad(f"expected {form} in N, got {text!r}") from None
        if values.size == 0:
            raise _bad(f"expected {form} in N, got {text!r}")
        if values.size > self.max_items:
            raise _bad(f"{values.size} gains; at most {self.max_items}")
        for v in values:
            if not self.gain.admits(float(v)):
                raise _bad(f"gain {v:g} is outside {self.gain.domain}")
        return values


_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ucx|ws|wss)://)?(?P<host>[A-Za-z0-9_.\-\[\]]+)"
                      r":(?P<port>\d{1,5})$")


@dataclass(frozen=True)
class Address:
    """A dask.distributed scheduler address: ``tcp://host:port`` or ``host:port``."""

    def __call__(self, text: str) -> str:
        m = _ADDRESS.match(text.strip())
        if m is None or not 1 <= int(m["port"]) <= 65535:
            raise _bad(f"expected a scheduler address such as tcp://host:8786, got {text!r}")
        return text.strip()


def _writable_folder(folder: Path) -> str | None:
    """Why nothing can be written in ``folder``, or None. Tries a real file: access
    bits say nothing for root or on a read-only mount."""
    if not folder.exists():
        return f"folder {folder} does not exist"
    if not folder.is_dir():
        return f"{folder} is not a folder"
    try:
        fd, probe = tempfile.mkstemp(prefix=".emva-probe.", dir=folder)
    except OSError as exc:
        return f"cannot write in {folder} ({exc.strerror or exc})"
    os.close(fd)
    os.unlink(probe)
    return None


@dataclass(frozen=True)
class OutputFile:
    """A file to write: its suffix one the writer supports, not a folder, its folder writable."""

    suffixes: tuple[str, ...]

    def __call__(self, text: str) -> Path:
        if not text.strip():
            raise _bad(f"expected a file name ending in {', '.join(self.suffixes)}")
        path = Path(text)
        if path.is_dir():
            raise _bad(f"{text} is a folder; give a file name inside it")
        if path.suffix.lower() not in self.suffixes:
            raise _bad(f"{text}: expected a file ending in {', '.join(self.suffixes)}")
        problem = _writable_folder(path.parent)
        if problem:
            raise _bad(f"{text}: {problem}")
        if path.exists() and not os.access(path, os.W_OK):
            raise _bad(f"{text}: the file exists and cannot be replaced")
        return path


@dataclass(frozen=True)
class OutputFolder:
    """A folder to write into: an existing writable folder, or a new one in a writable folder."""

    def __call__(self, text: str) -> Path:
        if not text.strip():
            raise _bad("expected a folder name")
        path = Path(text)
        if path.exists() and not path.is_dir():
            raise _bad(f"{text} exists and is not a folder")
        problem = _writable_folder(path if path.exists() else path.parent)
        if problem:
            raise _bad(f"{text}: {problem}")
        return path


@dataclass(frozen=True)
class InputFile:
    """A file to read: it exists, is a file and can be opened. Its content is parsed
    and validated by the loader, first thing in the command."""

    what: str

    def __call__(self, text: str) -> str:
        if not text.strip():
            raise _bad(f"expected {self.what}, got an empty name")
        path = Path(text)
        if not path.exists():
            raise _bad(f"{text}: no such file ({self.what})")
        if not path.is_file():
            raise _bad(f"{text} is not a file ({self.what})")
        try:
            with path.open("rb"):
                pass
        except OSError as exc:
            raise _bad(f"{text}: cannot read it ({exc.strerror or exc})") from None
        return text


def help_suffix(t: object) -> str:
    """What ``--help`` adds after an option's text: the domain of its kind."""
    if isinstance(t, Number):
        return f"in {t.domain}"
    if isinstance(t, Count):
        return f"{'odd, ' if t.odd else ''}{t.lo} to {t.hi}"
    if isinstance(t, OutputFile):
        return ", ".join(t.suffixes)
    return ""


class HelpFormatter(argparse.HelpFormatter):
    """Each option's help ends with its allowed values, read from its kind."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = super()._get_help_string(action) or ""
        extra = help_suffix(action.type)
        return f"{text} [{extra}]" if extra else text


class AtMost(argparse.Action):
    """A list option (``nargs="+"``) of at most ``max_items`` values."""

    def __init__(self, option_strings, dest, max_items: int, **kw):
        super().__init__(option_strings, dest, **kw)
        self.max_items = max_items

    def __call__(self, parser, namespace, values, option_string=None):
        if len(values) > self.max_items:
            parser.error(f"argument {option_string}: at most {self.max_items} values, "
                         f"got {len(values)}")
        setattr(namespace, self.dest, values)


# -- checks across options (first thing in a command's run) -----------------
def grid_size(kmin: float, kmax: float, dk: float, *, names: Sequence[str] = (
        "--kmin", "--kmax", "--dk"), limit: int = MAX_GAINS) -> int:
    """Gains on ``kmin, kmin + dk, ..., kmax``; refused beyond ``limit``."""
    lo, hi, step = names
    if kmax <= kmin:
        raise EmvaInputError(f"{hi} {kmax:g} must exceed {lo} {kmin:g}")
    n = math.floor((kmax - kmin) / dk + 1e-9) + 1
    if n > limit:
        raise EmvaInputError(
            f"{step} {dk:g} over [{kmin:g}, {kmax:g}] N gives {n:.3g} gains; at most {limit} "
            f"(raise {step} to at least {(kmax - kmin) / (limit - 1):.3g} N or narrow "
            f"{lo}/{hi})")
    return n


def refuse_together(args: argparse.Namespace, first: str, others: Sequence[str],
                    why: str) -> None:
    """``first`` given together with any of ``others`` (given = not None/False) is refused."""
    def given(flag: str) -> bool:
        value = getattr(args, flag.lstrip("-").replace("-", "_"))
        return value is not None and value is not False
    if given(first):
        for other in others:
            if given(other):
                raise EmvaInputError(f"{first} and {other} contradict each other: {why}")
