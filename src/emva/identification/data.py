"""Measured data: loading, validation and writing of the two kinds of record.

A *free-response record* is the valve released from the closed position and
oscillating freely to rest: a CSV file with a header line and the columns
``t`` (s) and ``x`` (m, gap to the upper core), optionally ``v`` (m/s).
The release is at ``t = 0`` from the first sample's state; samples with
``t < 0``, if any, are pre-trigger samples of the valve held at rest, and
then the release position is their mean (a single sample carries the full
sensor noise, which biases the fitted friction; see docs/identification.md).

An *onset record* holds closed-loop runs ``u = K sgn(v)`` started from rest
at several gains ``K``: the columns ``K`` (N), ``t`` (s), ``x`` (m),
optionally ``v``; one run is a block of consecutive rows with the same ``K``.
Samples with ``t < 0`` are pre-trigger samples (controller off, valve at
rest): their mean is the rest position the run starts from.

Every problem with a file raises :class:`~emva.errors.DataFileError` with a
one-line message that names the file, the line when there is one, and what
is expected.
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataFileError

__all__ = ["FreeRecord", "OnsetRecord", "OnsetRun", "load_free", "load_onset",
           "MIN_SAMPLES", "X_LIMIT"]

#: Fewest samples a free-response record (or one onset run) may have.
MIN_SAMPLES = 20
#: Largest plausible position in metres; larger values are taken as millimetres.
X_LIMIT = 0.1


@dataclass(frozen=True)
class FreeRecord:
    """A free-response record: ``t`` (s), ``x`` (m), optional ``v`` (m/s)."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray | None = None
    source: str = "<array>"

    def __post_init__(self) -> None:
        _check_arrays(self.source, self.t, self.x, self.v)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def fit_mask(self) -> np.ndarray:
        """Samples the cost uses: from the release on (all if none has t >= 0)."""
        m = self.t >= 0.0
        return m if np.count_nonzero(m) >= 2 else np.ones_like(m)

    @property
    def x_release(self) -> float:
        """Release position: mean of the pre-trigger samples, else the first sample."""
        pre = self.t < 0.0
        return float(np.mean(self.x[pre])) if np.any(pre) else float(self.x[0])

    @property
    def rate(self) -> float:
        """Mean sampling rate (Hz)."""
        return (self.t.size - 1) / self.duration

    def to_csv(self, path: str | Path) -> None:
        cols = {"t": self.t, "x": self.x}
        if self.v is not None:
            cols["v"] = self.v
        write_csv(path, cols)


@dataclass(frozen=True)
class OnsetRun:
    """One closed-loop run from rest at gain ``K`` (N).

    ``t < 0`` samples are pre-trigger samples at rest; the model starts at
    ``t = 0`` from :attr:`x_rest`.
    """

    K: float
    t: np.ndarray
    x: np.ndarray
    source: str = "<array>"

    def __post_init__(self) -> None:
        _check_arrays(f"{self.source} (run K = {self.K:g} N)", self.t, self.x, None)
        if not math.isfinite(self.K) or self.K < 0:
            raise DataFileError(f"{self.source}: gain K = {self.K!r} N: expected a finite "
                                f"number >= 0")

    @property
    def x_rest(self) -> float:
        """Rest position: mean of the pre-trigger samples (else the first sample)."""
        pre = self.t < 0.0
        return float(np.mean(self.x[pre])) if np.any(pre) else float(self.x[0])

    @property
    def fit_mask(self) -> np.ndarray:
        """Samples the cost uses: from the controller switch-on (t >= 0)."""
        return self.t >= 0.0


@dataclass(frozen=True)
class OnsetRecord:
    """The runs of an onset test, in the order of the file."""

    runs: tuple[OnsetRun, ...]
    source: str = "<array>"

    @property
    def gains(self) -> np.ndarray:
        return np.array([r.K for r in self.runs])

    def to_csv(self, path: str | Path) -> None:
        write_csv(path, {
            "K": np.concatenate([np.full(r.t.size, r.K) for r in self.runs]),
            "t": np.concatenate([r.t for r in self.runs]),
            "x": np.concatenate([r.x for r in self.runs]),
        })


# -- validation ----------------------------------------------------------------
def _check_arrays(source: str, t: np.ndarray, x: np.ndarray, v: np.ndarray | None) -> None:
    if t.ndim != 1 or x.shape != t.shape or (v is not None and v.shape != t.shape):
        raise DataFileError(f"{source}: t, x (and v) must be 1-D arrays of one length")
    if t.size < MIN_SAMPLES:
        raise DataFileError(f"{source}: {t.size} sample(s); at least {MIN_SAMPLES} are needed")
    for name, a in (("t", t), ("x", x), ("v", v)):
        if a is not None and not np.all(np.isfinite(a)):
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise DataFileError(f"{source}: sample {i + 1}: {name} = {a[i]} is not a finite "
                                f"number")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        raise DataFileError(f"{source}: sample {i + 2}: time does not increase (t = {t[i + 1]:g}"
                            f" s after {t[i]:g} s); samples must be sorted by time")
    big = float(np.max(np.abs(x)))
    if big > X_LIMIT:
        raise DataFileError(f"{source}: largest |x| = {big:g}: positions must be in metres, "
                            f"these look like millimetres (divide x by 1000)")


# -- reading -------------------------------------------------------------------
def _read_table(path: str | Path, required: Sequence[str], optional: Sequence[str],
                expected: str) -> tuple[dict[str, np.ndarray], list[int]]:
    """Columns of a CSV file as float arrays, plus the file line of each row."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{path}: cannot read the data file ({exc})") from None
    rows = [(i + 1, r) for i, r in enumerate(csv.reader(text.splitlines()))
            if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise DataFileError(f"{path}: empty file; expected a header line ({expected})")
    header_line, header = rows[0]
    names = [h.strip().lower() for h in header]
    if all(_is_number(h) for h in names):
        raise DataFileError(f"{path}: line {header_line} is numbers, not a header; the first "
                            f"line must name the columns ({expected})")
    for col in required:
        if col not in names:
            raise DataFileError(f"{path}: missing column {col!r} (header has "
                                f"{', '.join(names)}); expected {expected}")
    wanted = [c for c in (*required, *optional) if c in names]
    index = {c: names.index(c) for c in wanted}
    cols: dict[str, list[float]] = {c: [] for c in wanted}
    lines: list[int] = []
    for line, row in rows[1:]:
        if len(row) != len(names):
            raise DataFileError(f"{path}: line {line}: {len(row)} fields, the header has "
                                f"{len(names)}")
        for c in wanted:
            cell = row[index[c]].strip()
            try:
                value = float(cell)
            except ValueError:
                raise DataFileError(f"{path}: line {line}: {c} = {cell!r} is not a number") \
                    from None
            if not math.isfinite(value):
                raise DataFileError(f"{path}: line {line}: {c} = {cell} is not a finite number")
            cols[c].append(value)
        lines.append(line)
    return {c: np.asarray(v, dtype=float) for c, v in cols.items()}, lines


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _with_lines(path: str | Path, lines: list[int], t: np.ndarray) -> None:
    """Sorting and size errors that name the file line."""
    if t.size < MIN_SAMPLES:
        raise DataFileError(f"{path}: {t.size} data row(s); at least {MIN_SAMPLES} samples are "
                            f"needed")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0])
        raise DataFileError(f"{path}: line {lines[i + 1]}: time does not increase (t = "
                            f"{t[i + 1]:g} s after {t[i]:g} s); rows must be sorted by time")


_FREE_COLUMNS = "columns t (s), x (m) and optionally v (m/s)"


def load_free(path: str | Path) -> FreeRecord:
    """Read and validate a free-response record (see the module docstring)."""
    cols, lines = _read_table(path, ("t", "x"), ("v",), _FREE_COLUMNS)
    _with_lines(path, lines, cols["t"])
    return FreeRecord(cols["t"], cols["x"], cols.get("v"), source=str(path))


_ONSET_COLUMNS = "columns K (N), t (s), x (m), one block of rows per gain"


def load_onset(path: str | Path) -> OnsetRecord:
    """Read and validate an onset record (see the module docstring)."""
    cols, lines = _read_table(path, ("k", "t", "x"), (), _ONSET_COLUMNS)
    gains = cols["k"]
    if gains.size == 0:
        raise DataFileError(f"{path}: no data rows; expected {_ONSET_COLUMNS}")
    starts = np.flatnonzero(np.r_[True, gains[1:] != gains[:-1]])
    ends = np.r_[starts[1:], gains.size]
    seen: set[float] = set()
    runs = []
    for a, b in zip(starts, ends, strict=True):
        K = float(gains[a])
        if K in seen:
            raise DataFileError(f"{path}: line {lines[a]}: a second block of rows with K = "
                                f"{K:g} N; keep each run's rows together")
        seen.add(K)
        t = cols["t"][a:b]
        sub = lines[a:b]
        if t.size < MIN_SAMPLES:
            raise DataFileError(f"{path}: line {sub[0]}: run K = {K:g} N has {t.size} row(s); "
                                f"at least {MIN_SAMPLES} are needed")
        _with_lines(path, sub, t)
        runs.append(OnsetRun(K, t, cols["x"][a:b], source=str(path)))
    return OnsetRecord(tuple(runs), source=str(path))


# -- writing -------------------------------------------------------------------
def write_csv(path: str | Path, columns: dict[str, np.ndarray],
              index: tuple[str, Sequence[str]] | None = None) -> None:
    """Write columns with a header, atomically (an existing file is replaced
    only once the new one is complete); ``index`` is a leading text column."""
    write_atomic(path, _csv_text(columns, index))


def _csv_text(columns: dict[str, np.ndarray],
              index: tuple[str, Sequence[str]] | None = None) -> str:
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    head = [index[0]] if index else []
    lines = [",".join(head + names)]
    for i, row in enumerate(data):
        cells = [index[1][i]] if index else []
        lines.append(",".join(cells + [repr(float(c)) for c in row]))
    return "\n".join(lines) + "\n"


def write_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder."""
    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", dir=p.parent or Path("."))
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
