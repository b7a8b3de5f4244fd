"""Building blocks of the report: sections, their outputs and the cache."""

from __future__ import annotations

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
    cache key is made of those values and the settings, so editing a
    parameter recomputes only the sections that read it.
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
            relevant["magnet"] = dict(relevant["magnet"], table=params.digest())
        blob = json.dumps({"section": self.name, "settings": self.settings(quick),
                           "params": relevant, "version": _version(),
                           "code": _code_digest(self.compute)}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:20]


def _code_digest(func: Callable) -> str:
    """Hash of the section's source: results computed by other code are stale."""
    import inspect

    try:
        text = inspect.getsource(func)
    except (OSError, TypeError):
        return "unknown"
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _version() -> str:
    from .. import __version__

    return __version__


class SectionCache:
    """Section results stored as JSON beside the report, keyed by their inputs."""

    def __init__(self, folder: Path):
        self.folder = folder

    def _path(self, name: str) -> Path:
        return self.folder / f"{name}.json"

    def load(self, name: str, key: str, figure_dir: Path) -> SectionOutput | None:
        path = self._path(name)
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError):
            return None
        if data.get("key") != key:
            return None
        figures = [Figure(f["name"], f["caption"]) for f in data["figures"]]
        for f in figures:
            if not (figure_dir / f"{f.name}.png").exists():
                return None
        return SectionOutput(
            paragraphs=data["paragraphs"], figures=figures,
            tables=[Table(t["name"], t["caption"], t["columns"], t["rows"])
                    for t in data["tables"]],
            numbers=data["numbers"])

    def store(self, name: str, key: str, out: SectionOutput) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        data = {"key": key, "paragraphs": out.paragraphs,
                "figures": [{"name": f.name, "caption": f.caption} for f in out.figures],
                "tables": [{"name": t.name, "caption": t.caption, "columns": t.columns,
                            "rows": t.rows} for t in out.tables],
                "numbers": out.numbers}
        tmp = self._path(name).with_suffix(".tmp")
        tmp.write_text(json.dumps(data, default=_json_default))
        tmp.replace(self._path(name))


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)
