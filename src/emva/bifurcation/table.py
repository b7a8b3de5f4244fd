"""A tidy table of Poincaré points: one row per point, CSV or Parquet.

Columns: ``imax`` (A), ``direction`` (``forward``/``backward``), ``K`` (N),
``kind`` (``turn``: v = 0 and the motion goes on; ``impact``: a stop was hit,
``v`` is the incoming velocity; ``rest``: the run ended at rest there), ``x``
(m), ``v`` (m/s), ``t`` (s, time of the point within its run).
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataFileError, EmvaInputError

__all__ = ["COLUMNS", "PoincareTable"]

COLUMNS = ("imax", "direction", "K", "kind", "x", "v", "t")
_TEXT = ("direction", "kind")


@dataclass(frozen=True)
class PoincareTable:
    """Column arrays of equal length (see the module for their meaning)."""

    imax: np.ndarray
    direction: np.ndarray
    K: np.ndarray
    kind: np.ndarray
    x: np.ndarray
    v: np.ndarray
    t: np.ndarray

    @classmethod
    def from_rows(cls, rows: Iterable[Sequence]) -> PoincareTable:
        rows = list(rows)
        if not rows:
            return cls(**{name: _array(name, ()) for name in COLUMNS})
        cols = list(zip(*rows, strict=True))
        return cls(**{name: _array(name, c) for name, c in zip(COLUMNS, cols, strict=True)})

    @classmethod
    def concat(cls, tables: Iterable[PoincareTable]) -> PoincareTable:
        tables = list(tables)
        if not tables:
            return cls.from_rows([])
        return cls(**{c: np.concatenate([getattr(t, c) for t in tables]) for c in COLUMNS})

    def __len__(self) -> int:
        return int(self.K.size)

    def select(self, **equal) -> PoincareTable:
        """Rows whose columns equal the given values, e.g. ``select(direction="forward")``."""
        mask = np.ones(len(self), dtype=bool)
        for name, value in equal.items():
            if name not in COLUMNS:
                raise EmvaInputError(f"select: unknown column {name!r}; columns: {COLUMNS}")
            mask &= getattr(self, name) == value
        return self.take(mask)

    def take(self, mask: np.ndarray) -> PoincareTable:
        return PoincareTable(**{c: getattr(self, c)[mask] for c in COLUMNS})

    def rows(self) -> list[dict]:
        out = []
        for i in range(len(self)):
            out.append({c: (str(getattr(self, c)[i]) if c in _TEXT
                            else float(getattr(self, c)[i])) for c in COLUMNS})
        return out

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame({c: getattr(self, c) for c in COLUMNS})

    # -- files ----------------------------------------------------------------
    def write(self, path: str | Path) -> Path:
        """Write CSV (``.csv``) or Parquet (``.parquet``) by suffix."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".csv":
            self.to_csv(path)
        elif suffix in (".parquet", ".pq"):
            self.to_parquet(path)
        else:
            raise EmvaInputError(f"{path}: expected a file ending in .csv or .parquet")
        return path

    def to_csv(self, path: str | Path) -> None:
        with Path(path).open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for i in range(len(self)):
                w.writerow([getattr(self, c)[i] if c in _TEXT else repr(float(getattr(self, c)[i]))
                            for c in COLUMNS])

    def to_parquet(self, path: str | Path) -> None:
        pa, pq = _pyarrow()
        table = pa.table({c: (pa.array(getattr(self, c).astype(str)) if c in _TEXT
                              else pa.array(getattr(self, c).astype(float))) for c in COLUMNS})
        pq.write_table(table, str(path))

    @classmethod
    def read(cls, path: str | Path) -> PoincareTable:
        path = Path(path)
        if path.suffix.lower() in (".parquet", ".pq"):
            _, pq = _pyarrow()
            data = pq.read_table(str(path)).to_pydict()
        else:
            try:
                with path.open(newline="") as fh:
                    reader = csv.DictReader(fh)
                    data = {c: [] for c in COLUMNS}
                    for row in reader:
                        for c in COLUMNS:
                            data[c].append(row[c])
            except (OSError, KeyError) as exc:
                raise DataFileError(f"{path}: not a Poincaré table ({exc})") from None
        missing = [c for c in COLUMNS if c not in data]
        if missing:
            raise DataFileError(f"{path}: missing columns {', '.join(missing)}")
        return cls(**{c: _array(c, data[c]) for c in COLUMNS})


def _array(name: str, values) -> np.ndarray:
    if name in _TEXT:
        return np.asarray([str(v) for v in values], dtype=object)
    return np.asarray([float(v) for v in values], dtype=float)


def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - pyarrow is a declared extra
        raise EmvaInputError("Parquet output needs pyarrow: pip install 'emva[parquet]' "
                             "(or write .csv)") from None
    return pa, pq
