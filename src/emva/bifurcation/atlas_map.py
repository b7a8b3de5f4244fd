"""The brute-force 2-D map of an atlas: every ``(K, p)`` cell classified by the
simulator alone (:func:`emva.bifurcation.brute.classify_gain`).

The map is a tidy table, one row per cell: ``param, p, K, region, rest,
outer_open, outer_closed, settled, digest`` (``digest`` is the base parameter
set's). With a store (a Parquet file) the map is resumable: cells already in
the store are not recomputed, and the store is rewritten (atomically) after
each batch of rows, so an interrupted map continues where it stopped. Tasks
are whole rows of ``p`` and run through a runner (local processes or dask):
the cells are deterministic, so the runner never changes a number.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import EmvaInputError
from ..params import Params
from ..runner import Runner, serial
from ..simulate import Plant
from .brute import BruteOptions, classify_gain
from .second import SecondParameter

__all__ = ["AtlasMap", "COLUMNS", "brute_force_map"]

COLUMNS = ("param", "p", "K", "region", "rest", "outer_open", "outer_closed", "settled",
           "digest")


@dataclass(frozen=True)
class AtlasMap:
    """The classified cells (columns of :data:`COLUMNS`) and how many were computed
    in this call (``computed``) or read back from the store (``reused``)."""

    rows: tuple[dict, ...]
    computed: int
    reused: int

    def __len__(self) -> int:
        return len(self.rows)

    def region(self, p: float, K: float) -> str | None:
        for r in self.rows:
            if r["p"] == p and r["K"] == K:
                return r["region"]
        return None

    def summary(self) -> dict:
        regions: dict[str, int] = {}
        for r in self.rows:
            regions[r["region"]] = regions.get(r["region"], 0) + 1
        return {"cells": len(self.rows), "computed": self.computed, "reused": self.reused,
                "settled": sum(bool(r["settled"]) for r in self.rows), "regions": regions}

    def write(self, path: str | Path) -> Path:
        return _write(Path(path), list(self.rows))


def _write(path: Path, rows: list[dict]) -> Path:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({c: [r[c] for r in rows] for c in COLUMNS})
    tmp = path.with_name(path.name + ".partial")
    pq.write_table(table, tmp)
    os.replace(tmp, path)  # a reader never sees half a store
    return path


def _read(path: Path) -> list[dict]:
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    missing = [c for c in COLUMNS if c not in table.column_names]
    if missing:
        raise EmvaInputError(f"--out {path}: not an atlas map store (no {', '.join(missing)})")
    return table.to_pylist()


def _row_task(task: tuple) -> list[dict]:
    params, second, p, gains, brute, digest = task
    valve = second.apply(params, p)
    plant = Plant.from_params(valve)
    out = []
    for K in gains:
        c = classify_gain(valve, float(K), plant=plant, options=brute)
        out.append({"param": second.name, "p": float(p), "K": float(K), "region": c.region,
                    "rest": c.rest, "outer_open": c.outer[0], "outer_closed": c.outer[1],
                    "settled": c.settled, "digest": digest})
    return out


def _key(p: float, K: float) -> tuple[float, float]:
    return (round(float(p), 12), round(float(K), 12))


def brute_force_map(params: Params, param: str, p_values, k_values, *,
                    store: str | Path | None = None, runner: Runner | None = None,
                    brute: BruteOptions | None = None, batch: int | None = None) -> AtlasMap:
    """Classify every cell of ``k_values x p_values``; resume from ``store``."""
    second = SecondParameter.of(param, params)
    brute = brute or BruteOptions()
    digest = params.digest()
    p_values = [float(p) for p in np.asarray(p_values, dtype=float)]
    k_values = [float(k) for k in np.asarray(k_values, dtype=float)]
    for p in p_values:
        second.apply(params, p)  # a bad value fails here, before any cell runs
    done: dict[tuple[float, float], dict] = {}
    path = Path(store) if store is not None else None
    if path is not None and path.exists():
        for r in _read(path):
            if r["digest"] != digest or r["param"] != second.name:
                raise EmvaInputError(f"--out {path}: the store holds a map of {r['param']} for "
                                     "another parameter set; give a new file")
            done[_key(r["p"], r["K"])] = r
    reused = sum(1 for p in p_values for K in k_values if _key(p, K) in done)
    tasks = []
    for p in p_values:
        todo = [K for K in k_values if _key(p, K) not in done]
        if todo:
            tasks.append((params, second, p, todo, brute, digest))
    runner = serial(runner)
    size = batch or max(1, 2 * getattr(runner, "workers", 1))
    computed = 0
    # one stage for the whole map, counted per row of cells; its batches run inside it
    with runner.progress.stage("atlas map", len(tasks), "row") as stage:
        for i in range(0, len(tasks), size):
            batch_rows = runner.map(_row_task, tasks[i:i + size], stage="atlas map")
            for rows in batch_rows:
                for r in rows:
                    done[_key(r["p"], r["K"])] = r
                    computed += 1
            stage.advance(len(batch_rows))
            if path is not None:
                _write(path, sorted(done.values(), key=lambda r: (r["p"], r["K"])))
    rows = tuple(done[_key(p, K)] for p in p_values for K in k_values)
    return AtlasMap(rows, computed, reused)
