"""``build_report``: compute (or reuse) every section and write the page."""

from __future__ import annotations

import csv
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..params import Params
from ..runner import Runner, serial
from ._base import SectionCache, SectionOutput, Table
from ._html import render_page
from .sections import SECTIONS, comparison_table

__all__ = ["ReportResult", "build_report"]


@dataclass(frozen=True)
class ReportResult:
    index: Path
    computed: list[str]
    reused: list[str]
    comparison: Table
    seconds: float


def _section_task(task: tuple) -> SectionOutput:
    return _run_section(*task)


def _run_section(name: str, params: Params, quick: bool, fig_dir: str) -> SectionOutput:
    """Compute one section in a worker and save its figures (PNG and SVG)."""
    import matplotlib.pyplot as plt

    section = next(s for s in SECTIONS if s.name == name)
    out = section.compute(params, section.settings(quick))
    for f in out.figures:
        if f.figure is not None:
            for suffix in (".png", ".svg"):
                f.figure.savefig(Path(fig_dir) / f"{f.name}{suffix}", dpi=110)
            plt.close(f.figure)
            f.figure = None
    return out


def _warm_up(kernel: str) -> float:
    """Compile (or load from the cache) one simulator kernel; returns seconds.

    Done first, one kernel per worker, so that the two compilations of a
    fresh install run side by side instead of inside the sections.
    """
    t0 = time.perf_counter()
    from ..params import load_params

    params = load_params()
    if kernel == "digital":
        from ..digital import simulate_digital

        simulate_digital(params, t_end=1e-3)
    else:
        from ..simulate import simulate

        simulate(params, t_end=1e-3)
    return time.perf_counter() - t0


def _stderr_progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def build_report(
    params: Params,
    out_dir: str | Path = "report",
    *,
    quick: bool = False,
    runner: Runner | None = None,
    progress: Callable[[str], None] | None = _stderr_progress,
    sections: list[str] | None = None,
) -> ReportResult:
    """Write ``out_dir/index.html`` with figures (PNG, SVG) and tables (CSV).

    Sections whose inputs (the parameters they read and the settings) have
    not changed since the last run in ``out_dir`` are reused from its cache.
    The sections to compute are tasks of ``runner`` (default: here, in
    order); each is cached as soon as it is done, so an interrupted report
    keeps the finished ones.
    """
    start = time.perf_counter()
    say = progress or (lambda _m: None)
    out = Path(out_dir)
    fig_dir, tab_dir = out / "figures", out / "tables"
    for d in (fig_dir, tab_dir):
        d.mkdir(parents=True, exist_ok=True)
    cache = SectionCache(out / ".cache")
    chosen = [s for s in SECTIONS if sections is None or s.name in sections]
    keys = {s.name: s.cache_key(params, quick) for s in chosen}
    results: dict[str, SectionOutput] = {}
    todo = []
    for s in chosen:
        hit = cache.load(s.name, keys[s.name], fig_dir)
        if hit is None:
            todo.append(s)
        else:
            results[s.name] = hit
            say(f"[cached]   {s.title}")
    n_done = 0
    say(f"computing {len(todo)} of {len(chosen)} sections"
        f"{' (quick mode)' if quick else ''}...")
    if todo:
        runner = serial(runner)
        if runner.workers > 1 and len(todo) > 1:
            # compile both simulators side by side, one per worker, first
            kernels = ["ideal"] + (["digital"] if any(s.name == "bench" for s in todo)
                                   else [])
            warm = runner.map(_warm_up, kernels, stage="simulators")
            say(f"simulators ready ({max(warm):.1f} s)")
        tasks = [(s.name, params, quick, str(fig_dir)) for s in todo]
        for i, output in runner.completed(_section_task, tasks, stage="sections",
                                          parts=[s.name for s in todo]):
            s = todo[i]
            results[s.name] = output
            cache.store(s.name, keys[s.name], output)
            n_done += 1
            say(f"[{n_done}/{len(todo)}]    {s.title} "
                f"({time.perf_counter() - start:.1f} s elapsed)")
    numbers: dict = {}
    for r in results.values():
        numbers.update(r.numbers)
    is_preset = params.source.startswith("preset dibernardo2012") and _is_pristine(params)
    comparison = comparison_table(numbers, params, is_preset)
    for s in chosen:
        for t in results[s.name].tables:
            _write_csv(tab_dir / f"{t.name}.csv", t)
    _write_csv(tab_dir / f"{comparison.name}.csv", comparison)
    page = render_page(params, [(s, results[s.name]) for s in chosen], comparison, quick)
    index = out / "index.html"
    tmp = index.with_suffix(".tmp")
    tmp.write_text(page, encoding="utf-8")
    tmp.replace(index)
    seconds = time.perf_counter() - start
    say(f"report: {index} ({seconds:.1f} s)")
    return ReportResult(index=index, computed=[s.name for s in todo],
                        reused=[s.name for s in chosen if s not in todo],
                        comparison=comparison, seconds=seconds)


def _is_pristine(params: Params) -> bool:
    from ..params import load_params

    return params.digest() == load_params(preset="dibernardo2012").digest()


def _write_csv(path: Path, table: Table) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(table.columns)
        w.writerows(table.rows)
