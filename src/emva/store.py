"""Resumable results of a long run, chunk by chunk, in Parquet.

A :class:`ChunkStore` for ``FILE.parquet`` keeps every finished chunk (a
task's rows) as its own file in ``FILE.parquet.partial/`` while the run goes
on, each written under a temporary name and renamed, so an interrupt never
leaves half a chunk. When the run is complete the chunks are joined, in
order, into ``FILE.parquet`` and the folder is removed.

The run is identified by ``run``, a JSON-able mapping of the inputs that
define it (the parameter set's digest, the options, the seed): it is stored
in every file's metadata. Chunks of a run with the same inputs are loaded
instead of recomputed; a finished ``FILE.parquet`` of the same run is read
back whole; files of a run with other inputs are discarded and the run
starts over (:attr:`ChunkStore.notice` says why).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import EmvaInputError

__all__ = ["Chunk", "ChunkStore"]

_RUN = b"emva.run"
_PARTS = b"emva.parts"
_META = b"emva.chunk"


def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - pyarrow is a declared extra
        raise EmvaInputError("Parquet output needs pyarrow: pip install 'emva[parquet]'") \
            from None
    return pa, pq


class Chunk:
    """Rows of one task (``columns``: equal-length arrays) and a small JSON
    mapping ``meta`` of what the rows do not hold."""

    def __init__(self, columns: Mapping[str, Any], meta: Mapping[str, Any] | None = None):
        self.columns = {k: np.asarray(v) for k, v in columns.items()}
        self.meta = dict(meta or {})

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0


def _run_text(run: Mapping[str, Any]) -> str:
    return json.dumps(run, sort_keys=True, separators=(",", ":"), default=str)


def _differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    keys = sorted(set(old) | set(new))
    return [k for k in keys if _run_text({k: old.get(k)}) != _run_text({k: new.get(k)})]


class ChunkStore:
    """``path`` (``.parquet``) for the run described by ``run`` (see the module)."""

    def __init__(self, path: str | Path, run: Mapping[str, Any]) -> None:
        self.path = Path(path)
        if self.path.suffix.lower() != ".parquet":
            raise EmvaInputError(f"{self.path}: a resumable store is a .parquet file")
        self.run = json.loads(_run_text(run))
        self._run_bytes = _run_text(self.run).encode()
        self.key = hashlib.sha256(self._run_bytes).hexdigest()[:16]
        self.parts = self.path.with_name(self.path.name + ".partial")
        self.notice: str | None = None
        self._loaded: dict[str, Chunk] | None = None

    # -- reading ---------------------------------------------------------------
    def load(self) -> dict[str, Chunk]:
        """The finished chunks of this run, by name (none on a fresh start)."""
        if self._loaded is None:
            self._loaded = self._load()
        return dict(self._loaded)

    def _load(self) -> dict[str, Chunk]:
        pa, pq = _pyarrow()
        if self.path.is_file():
            meta = self._metadata(self.path)
            if meta is not None and meta.get(_RUN) == self._run_bytes and _PARTS in meta:
                table = pq.read_table(str(self.path))
                out = {}
                for name, start, stop, cmeta in json.loads(meta[_PARTS]):
                    part = table.slice(start, stop - start)
                    out[name] = Chunk({c: part.column(c).to_numpy(zero_copy_only=False)
                                       for c in part.column_names}, cmeta)
                return out
            self._note_other_run(meta)
        if not self.parts.is_dir():
            return {}
        meta_file = self.parts / "run.json"
        try:
            same = meta_file.read_bytes() == self._run_bytes
        except OSError:
            same = False
        if not same:
            try:
                old = json.loads(meta_file.read_text())
            except (OSError, ValueError):
                old = None
            self._note_other_run({_RUN: _run_text(old).encode()} if isinstance(old, dict)
                                 else None)
            shutil.rmtree(self.parts, ignore_errors=True)
            return {}
        out = {}
        for f in sorted(self.parts.glob("*.parquet")):
            try:
                table = pq.read_table(str(f))
            except (OSError, pa.ArrowException):
                continue  # unreadable: the chunk is computed again
            meta = table.schema.metadata or {}
            if meta.get(_RUN) != self._run_bytes or _META not in meta:
                continue
            cmeta = json.loads(meta[_META])
            out[cmeta["name"]] = Chunk({c: table.column(c).to_numpy(zero_copy_only=False)
                                        for c in table.column_names}, cmeta["meta"])
        return out

    def _metadata(self, path: Path) -> dict | None:
        pa, pq = _pyarrow()
        try:
            return dict(pq.read_schema(str(path)).metadata or {})
        except (OSError, pa.ArrowException):
            return None

    def _note_other_run(self, meta: dict | None) -> None:
        try:
            old = json.loads(meta[_RUN]) if meta and _RUN in meta else None
        except ValueError:
            old = None
        if isinstance(old, dict):
            why = ", ".join(_differences(old, self.run)) or "inputs"
            self.notice = f"{self.path}: written by a run with other {why}; starting over"
        else:
            self.notice = f"{self.path}: not a result of this run; starting over"

    # -- writing ---------------------------------------------------------------
    def _table(self, chunk: Chunk, metadata: dict[bytes, bytes]):
        pa, _ = _pyarrow()
        cols = {}
        for name, values in chunk.columns.items():
            cols[name] = pa.array(values.astype(str) if values.dtype == object else values)
        return pa.table(cols).replace_schema_metadata(metadata)

    def save(self, name: str, chunk: Chunk) -> None:
        """Keep one finished chunk (atomically: whole or not at all)."""
        _, pq = _pyarrow()
        if self._loaded is None:
            self.load()
        self.parts.mkdir(parents=True, exist_ok=True)
        meta_file = self.parts / "run.json"
        if not meta_file.exists():
            tmp = meta_file.with_suffix(f".tmp{os.getpid()}")
            tmp.write_bytes(self._run_bytes)
            tmp.replace(meta_file)
        table = self._table(chunk, {_RUN: self._run_bytes, _META: json.dumps(
            {"name": name, "meta": chunk.meta}).encode()})
        safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name)
        target = self.parts / f"{safe}.parquet"
        tmp = self.parts / f".{safe}.tmp{os.getpid()}"
        pq.write_table(table, str(tmp))
        tmp.replace(target)
        assert self._loaded is not None
        self._loaded[name] = chunk

    def finish(self, order: list[str]) -> Path:
        """Join the chunks named in ``order`` into the final file."""
        pa, pq = _pyarrow()
        chunks = self.load()
        missing = [n for n in order if n not in chunks]
        if missing:
            raise EmvaInputError(f"{self.path}: chunks {missing} are not finished")
        tables, parts, start = [], [], 0
        for n in order:
            t = self._table(chunks[n], {})
            tables.append(t)
            parts.append([n, start, start + t.num_rows, chunks[n].meta])
            start += t.num_rows
        table = pa.concat_tables(tables) if tables else pa.table({})
        table = table.replace_schema_metadata({_RUN: self._run_bytes,
                                               _PARTS: json.dumps(parts).encode()})
        tmp = self.path.with_name(f".{self.path.name}.tmp{os.getpid()}")
        pq.write_table(table, str(tmp))
        tmp.replace(self.path)
        shutil.rmtree(self.parts, ignore_errors=True)
        return self.path
