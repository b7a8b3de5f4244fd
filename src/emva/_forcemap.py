"""Reading and checking a tabulated force map (CSV ``i,g,F``), without scipy.

The parameter set checks its force map when it is loaded (so ``emva params
show`` refuses a missing, unreadable or incomplete map), and the force law
builds its splines from the same grid. A map is read once per file version:
the result is cached by path, size and modification time.
"""

from __future__ import annotations

import csv
import functools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import DataFileError

__all__ = ["ForceGrid", "read_force_map"]


@dataclass(frozen=True)
class ForceGrid:
    """Force ``forces[j, k]`` (N) at current ``currents[j]`` (A) and gap ``gaps[k]`` (m)."""

    currents: np.ndarray
    gaps: np.ndarray
    forces: np.ndarray


def read_force_map(path: str | Path) -> ForceGrid:
    """The checked grid of a force-map CSV; :class:`DataFileError` naming the file otherwise."""
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read the force map ({exc.strerror or exc})") \
            from None
    return _read(str(path), st.st_size, st.st_mtime_ns)


@functools.lru_cache(maxsize=16)
def _read(path: str, size: int, mtime_ns: int) -> ForceGrid:
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise DataFileError(f"{path}: cannot read the force map ({exc})") from None
    if not rows or not {"i", "g", "F"} <= set(rows[0]):
        raise DataFileError(f"{path}: a force map needs the header line i,g,F (A, m, N)")
    try:
        data = np.array([[float(r["i"]), float(r["g"]), float(r["F"])] for r in rows])
    except (TypeError, ValueError):
        raise DataFileError(f"{path}: every row needs numbers in i, g and F") from None
    if not np.all(np.isfinite(data)):
        raise DataFileError(f"{path}: the force map holds a non-finite value")
    i_axis, g_axis = np.unique(data[:, 0]), np.unique(data[:, 1])
    if i_axis.size < 4 or g_axis.size < 4:
        raise DataFileError(f"{path}: need at least 4 currents and 4 gaps on the grid")
    if g_axis[0] <= 0 or g_axis[-1] > 0.1:
        raise DataFileError(f"{path}: gaps must lie in (0, 0.1] m (did you give millimetres?)")
    if i_axis[0] < 0:
        raise DataFileError(f"{path}: currents must be >= 0 A")
    if data.shape[0] != i_axis.size * g_axis.size:
        raise DataFileError(
            f"{path}: the nodes do not form a full grid ({i_axis.size} currents x "
            f"{g_axis.size} gaps needs {i_axis.size * g_axis.size} rows)")
    grid = np.full((i_axis.size, g_axis.size), np.nan)
    grid[np.searchsorted(i_axis, data[:, 0]), np.searchsorted(g_axis, data[:, 1])] = data[:, 2]
    if np.isnan(grid).any():
        raise DataFileError(f"{path}: a grid node appears twice and another is missing")
    if np.any(np.diff(grid, axis=0) < 0):
        raise DataFileError(
            f"{path}: the force decreases with the current somewhere; "
            f"a force map must be non-decreasing in i at every gap")
    for a in (i_axis, g_axis, grid):
        a.setflags(write=False)
    return ForceGrid(i_axis, g_axis, grid)
