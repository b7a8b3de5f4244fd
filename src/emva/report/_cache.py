"""Section results on disk: staged when finished, published whole, reused when intact.

Layout of an output folder ``DIR``::

    DIR/index.html, DIR/figures/, DIR/tables/   what the reader sees
    DIR/.cache/<section>.json                   entry of a published section
    DIR/.cache/staged/<section>/                a finished section not yet published:
                                                its figures/, tables/ and entry.json
    DIR/.lock                                   held by the report writing into DIR

Rules:

1. A section is computed into a fresh folder under ``.cache/staged`` (figures,
   tables, then its entry) and renamed to ``staged/<section>`` when complete:
   an interrupted section leaves only a temporary folder, removed by the next
   run; a finished one survives an interrupt and is reused by the next run.
2. Publishing a staged section removes its old entry, moves its files into
   ``figures/`` and ``tables/`` and moves its entry into ``.cache`` last: an
   entry is present only when every file it vouches for is in place.
3. An entry records its section, key (the inputs), the sha256 of every file it
   vouches for, the section's output, and a digest of all of that. It is used
   only if it parses, has every field, its digest matches (an edited entry is
   refused), its key is the one asked for and every file has its digest (a
   missing, empty or foreign file is refused). Anything else is recomputed;
   a damaged entry, as opposed to one of other inputs, gets a one-line notice.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil
import sys
import uuid
from pathlib import Path
from typing import Any

from ..errors import EmvaInputError
from ._base import Figure, SectionOutput, Table

FORMAT = 1  # of the entries; entries of another format are recomputed
_JSON_TYPES = {list: "an array", type(None): "null", str: "a string", int: "a number",
               float: "a number", bool: "a boolean"}
_FIELDS = ("format", "section", "key", "files", "output", "reads", "digest")


def notice(message: str) -> None:
    """One line on stderr about the cache: it is advisory, the run goes on."""
    print(f"emva report: {message}", file=sys.stderr, flush=True)


class ReportFolder:
    """The paths of one output folder and the operations on its cache."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.cache = self.root / ".cache"
        self.staged = self.cache / "staged"

    def entry_path(self, name: str) -> Path:
        return self.cache / f"{name}.json"

    def staged_dir(self, name: str) -> Path:
        return self.staged / name

    # -- before any work ----------------------------------------------------
    def prepare(self) -> None:
        """Create the folders; put right what is ours to put right.

        Called with the lock held. A file where the cache folder belongs is
        replaced (the cache is advisory); a file where the output folders
        belong is the user's and is refused. Temporary folders of interrupted
        sections are removed.
        """
        for d in (self.root / "figures", self.root / "tables"):
            if d.exists() and not d.is_dir():
                raise EmvaInputError(f"{d}: exists and is not a folder; move it away or "
                                     "choose another output folder")
            d.mkdir(exist_ok=True)
        for d in (self.cache, self.staged):
            if d.is_symlink() or (d.exists() and not d.is_dir()):
                notice(f"{d} is not a folder; replacing it (every section is recomputed)")
                d.unlink()
            d.mkdir(exist_ok=True)
        for p in self.staged.iterdir():
            if p.name.startswith(".") or not p.is_dir():
                _remove(p)

    # -- reading ------------------------------------------------------------
    def published(self, name: str, key: str) -> SectionOutput | None:
        """The published output of ``name`` if its entry and files are intact."""
        return self._load(self.entry_path(name), self.root, name, key)

    def staged_output(self, name: str, key: str) -> SectionOutput | None:
        """The output of a finished, unpublished ``name`` with this key, if intact."""
        d = self.staged_dir(name)
        return self._load(d / "entry.json", d, name, key) if d.exists() else None

    def _load(self, path: Path, root: Path, name: str, key: str) -> SectionOutput | None:
        entry, problem = read_entry(path, name)
        if problem is None and entry is not None:
            if entry["key"] != key:
                return None  # other inputs: recomputed, nothing is wrong
            problem = _files_problem(entry["files"], root)
        if problem is not None:
            notice(f"cache entry {path} {problem}; recomputing {name}")
            return None
        return None if entry is None else output_from_entry(entry)

    # -- writing ------------------------------------------------------------
    def stage(self, name: str, key: str, out: SectionOutput, reads: set[str],
              save_figure: Any) -> None:
        """Write a computed section under ``staged/<name>`` (rule 1).

        ``save_figure(figure, path)`` writes one figure file.
        """
        tmp = self.staged / f".{name}.{os.getpid()}.{uuid.uuid4().hex[:8]}"
        (tmp / "figures").mkdir(parents=True)
        (tmp / "tables").mkdir()
        files = {}
        for f in out.figures:
            for suffix in (".png", ".svg"):
                rel = f"figures/{f.name}{suffix}"
                save_figure(f.figure, tmp / rel)
                files[rel] = file_digest(tmp / rel)
        entry = make_entry(name, key, out, reads, {})
        for t in entry["output"]["tables"]:
            rel = f"tables/{t['name']}.csv"
            write_csv(tmp / rel, t["columns"], t["rows"])
            files[rel] = file_digest(tmp / rel)
        entry = make_entry(name, key, out, reads, files)
        _write_text(tmp / "entry.json", json.dumps(entry, sort_keys=True, indent=1))
        final = self.staged_dir(name)
        if final.exists() or final.is_symlink():
            _remove(final)
        tmp.rename(final)

    def publish(self, name: str) -> None:
        """Move a staged section into place, its entry last (rule 2)."""
        d = self.staged_dir(name)
        entry = json.loads((d / "entry.json").read_text())
        target = self.entry_path(name)
        if target.exists() or target.is_symlink():
            _remove(target)
        for rel in entry["files"]:
            dest = self.root / rel
            if dest.is_dir() and not dest.is_symlink():
                shutil.rmtree(dest)
            os.replace(d / rel, dest)
        os.replace(d / "entry.json", target)
        shutil.rmtree(d)


# -- entries ----------------------------------------------------------------


def make_entry(name: str, key: str, out: SectionOutput, reads: set[str],
               files: dict[str, str]) -> dict:
    """The entry of a section, in its JSON form (numbers as JSON numbers)."""
    output = {"paragraphs": out.paragraphs,
              "figures": [{"name": f.name, "caption": f.caption} for f in out.figures],
              "tables": [{"name": t.name, "caption": t.caption, "columns": t.columns,
                          "rows": t.rows} for t in out.tables],
              "numbers": out.numbers}
    body = {"format": FORMAT, "section": name, "key": key, "files": dict(files),
            "output": output, "reads": sorted(reads)}
    body = json.loads(json.dumps(body, default=_json_default))
    body["digest"] = _body_digest(body)
    return body


def read_entry(path: Path, name: str) -> tuple[dict | None, str | None]:
    """``(entry, None)`` if intact, ``(None, None)`` if absent, ``(None, why)`` if damaged."""
    if not (path.exists() or path.is_symlink()):
        return None, None
    try:
        entry = json.loads(path.read_text(encoding="utf-8"))
    except IsADirectoryError:
        return None, "is a folder"
    except UnicodeError:
        return None, "is not UTF-8 text"
    except OSError as exc:
        return None, f"cannot be read ({exc.strerror or exc})"
    except ValueError:
        return None, "is not valid JSON"
    if not isinstance(entry, dict):
        return None, f"is not a JSON object ({_JSON_TYPES.get(type(entry), 'other')})"
    missing = [f for f in _FIELDS if f not in entry]
    if missing:
        return None, f"lacks {', '.join(missing)}"
    if entry["format"] != FORMAT:
        return None, f"has format {entry['format']!r}, not {FORMAT}"
    body = {k: v for k, v in entry.items() if k != "digest"}
    if entry["digest"] != _body_digest(body):
        return None, "was edited (its digest does not match its content)"
    if entry["section"] != name:
        return None, f"belongs to section {entry['section']!r}"
    if not _well_formed(entry):
        return None, "has fields of the wrong type"
    return entry, None


def output_from_entry(entry: dict) -> SectionOutput:
    out = entry["output"]
    return SectionOutput(
        paragraphs=list(out["paragraphs"]),
        figures=[Figure(f["name"], f["caption"]) for f in out["figures"]],
        tables=[Table(t["name"], t["caption"], t["columns"], t["rows"]) for t in out["tables"]],
        numbers=dict(out["numbers"]))


def _well_formed(entry: dict) -> bool:
    out, files = entry["output"], entry["files"]
    try:
        return (isinstance(files, dict) and all(isinstance(v, str) for v in files.values())
                and isinstance(out, dict) and isinstance(out["paragraphs"], list)
                and isinstance(out["numbers"], dict)
                and all(isinstance(f["name"], str) and isinstance(f["caption"], str)
                        and f"figures/{f['name']}.png" in files for f in out["figures"])
                and all(isinstance(t["name"], str) and isinstance(t["rows"], list)
                        and isinstance(t["columns"], list) and isinstance(t["caption"], str)
                        for t in out["tables"]))
    except (KeyError, TypeError):
        return False


def _files_problem(files: dict[str, str], root: Path) -> str | None:
    for rel, digest in files.items():
        path = root / rel
        if ".." in Path(rel).parts or Path(rel).is_absolute():
            return f"names a file outside the report ({rel})"
        if not path.is_file():
            return f"vouches for {rel}, which is missing"
        if file_digest(path) != digest:
            return f"vouches for {rel}, whose content differs"
    return None


def _body_digest(body: dict) -> str:
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def file_digest(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, tuple):
        return list(obj)
    return str(obj)


# -- files ------------------------------------------------------------------


def write_csv(path: Path, columns: list, rows: list) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        w.writerows(rows)


def write_atomic(path: Path, write: Any) -> None:
    """``write(tmp_path)`` then rename over ``path``: never a half-written file."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _write_text(path: Path, text: str) -> None:
    path.write_text(text, encoding="utf-8")


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)
