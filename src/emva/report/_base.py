"""Building blocks of the report: sections, their outputs and their cache keys."""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..params import Params


@dataclass
class Table:
    """A table of the report: written as CSV and drawn as HTML."""

    name: str
    caption: str
    columns: list[str]
    rows: list[list[Any]]


@dataclass
class Figure:
    """A figure file stem, its caption and the matplotlib figure to save."""

    name: str
    caption: str
    figure: Any = None  # matplotlib Figure while computing; None once saved


@dataclass
class SectionOutput:
    """What a section computed: text, figures, tables and headline numbers."""

    paragraphs: list[str] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    numbers: dict[str, float | bool | None] = field(default_factory=dict)


@dataclass(frozen=True)
class Section:
    """One part of the report.

    ``depends_on`` lists the parameter sections its result depends on: the
    cache key is made of those values, the settings and the code of the
    package, so editing a parameter recomputes only the sections that read
    it. The report records the sections each computation actually reads, and
    the tests check them against this declaration.
    """

    name: str
    title: str
    depends_on: tuple[str, ...]
    compute: Callable[[Params, dict], SectionOutput]
    settings: Callable[[bool], dict]

    def cache_key(self, params: Params, quick: bool) -> str:
        values = params.to_dict()
        relevant = {s: values.get(s, {}) for s in self.depends_on}
        if "magnet" in self.depends_on and params["magnet.law"] == "table":
            # the map's content, not its file name
            relevant["magnet"] = dict(relevant["magnet"],
                                      table=_file_digest(params.table_path()))
        blob = json.dumps({"section": self.name, "settings": self.settings(quick),
                           "params": relevant, "code": code_digest()},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:20]


def _file_digest(path: Path) -> str:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return "missing"


@functools.cache
def code_digest() -> str:
    """Digest of the package's version and source: results of other code are stale.

    Every section runs the simulators and analyses below it, so the whole
    package (modules and bundled presets) counts as its code.
    """
    from .. import __version__

    return f"{__version__}-{source_digest(Path(__file__).resolve().parent.parent)}"


def source_digest(root: Path) -> str:
    """Digest of the ``.py``, ``.toml`` and ``.csv`` files under ``root``, by path and content."""
    h = hashlib.sha256()
    files = sorted(p for p in root.rglob("*") if p.suffix in (".py", ".toml", ".csv")
                   and "__pycache__" not in p.parts and p.is_file())
    for p in files:
        h.update(p.relative_to(root).as_posix().encode() + b"\0")
        h.update(hashlib.sha256(p.read_bytes()).digest())
    return h.hexdigest()[:16]
