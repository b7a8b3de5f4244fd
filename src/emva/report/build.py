"""``build_report``: compute (or reuse) every section and write the page."""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ..errors import EmvaInputError
from ..params import Params, recording_reads
from ..runner import Runner, serial
from ._base import SectionOutput, Table
from ._cache import ReportFolder, notice, write_atomic, write_csv
from ._html import render_page
from ._lock import FolderLock
from .sections import SECTIONS, comparison_table

__all__ = ["ReportResult", "build_report"]


@dataclass(frozen=True)
class ReportResult:
    index: Path
    computed: list[str]
    reused: list[str]
    comparison: Table
    seconds: float


def _section_task(task: tuple) -> str:
    return _run_section(*task)


def _run_section(name: str, params: Params, quick: bool, out_dir: str, key: str) -> str:
    """Compute one section (in a worker) and stage it whole: figures, tables, entry."""
    from ..plotting._style import close_figure, write_reproducible

    def save(fig, path: Path) -> None:
        write_reproducible(fig, path, dpi=110)

    section = next(s for s in SECTIONS if s.name == name)
    with recording_reads() as reads:
        out = section.compute(params, section.settings(quick))
    try:
        ReportFolder(out_dir).stage(name, key, out, reads, save)
    finally:
        for f in out.figures:
            if f.figure is not None:
                close_figure(f.figure)
                f.figure = None
    return name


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
    wait: float = 0.0,
) -> ReportResult:
    """Write ``out_dir/index.html`` with figures (PNG, SVG) and tables (CSV).

    Sections whose inputs (the parameters they read, the settings and the
    package's code) have not changed since the last run in ``out_dir`` are
    reused from its cache, and so are the finished sections of an
    interrupted run. Each computed section is published whole, its figures,
    tables and cache entry together, once every section is done. One report
    writes into a folder at a time: another one waits ``wait`` seconds, then
    :class:`~emva.report.FolderBusyError`. The sections to compute are tasks
    of ``runner`` (default: here, in order).
    """
    start = time.perf_counter()
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise EmvaInputError(f"{out}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise EmvaInputError(f"{out}: cannot create the output folder ({exc.strerror})") from None
    with FolderLock(out, wait=wait) as lock:
        if lock.stale_owner:
            notice(f"took over the lock of a run that ended without releasing it "
                   f"({lock.stale_owner})")
        return _build_locked(params, out, quick=quick, runner=serial(runner),
                             say=progress or (lambda _m: None), sections=sections, start=start)


def _build_locked(params: Params, out: Path, *, quick: bool, runner: Runner,
                  say: Callable[[str], None], sections: list[str] | None,
                  start: float) -> ReportResult:
    folder = ReportFolder(out)
    folder.prepare()  # the cache's own folder problems, before any work
    chosen = [s for s in SECTIONS if sections is None or s.name in sections]
    keys = {s.name: s.cache_key(params, quick) for s in chosen}
    results: dict[str, SectionOutput] = {}
    to_publish: list[str] = []
    todo = []
    for s in chosen:
        hit = folder.published(s.name, keys[s.name])
        if hit is None:
            hit = folder.staged_output(s.name, keys[s.name])
            if hit is not None:
                to_publish.append(s.name)
        if hit is None:
            todo.append(s)
        else:
            results[s.name] = hit
            say(f"[cached]   {s.title}")
    n_done = 0
    out_path = str(out)
    say(f"computing {len(todo)} of {len(chosen)} sections"
        f"{' (quick mode)' if quick else ''}...")
    if todo:
        if runner.workers > 1 and len(todo) > 1:
            # compile both simulators side by side, one per worker, first
            kernels = ["ideal"] + (["digital"] if any(s.name == "bench" for s in todo)
                                   else [])
            warm = runner.map(_warm_up, kernels, stage="simulators")
            say(f"simulators ready ({max(warm):.1f} s)")
        tasks = [(s.name, params, quick, out_path, keys[s.name]) for s in todo]
        for i, _ in runner.completed(_section_task, tasks, stage="sections",
                                     parts=[s.name for s in todo]):
            n_done += 1
            say(f"[{n_done}/{len(todo)}]    {todo[i].title} "
                f"({time.perf_counter() - start:.1f} s elapsed)")
    for s in todo:
        staged = folder.staged_output(s.name, keys[s.name])
        if staged is None:  # pragma: no cover - a section just staged is intact
            raise RuntimeError(f"section {s.name}: its staged result is not readable")
        results[s.name] = staged
        to_publish.append(s.name)
    numbers: dict = {}
    for s in chosen:
        numbers.update(results[s.name].numbers)
    is_preset = params.source.startswith("preset dibernardo2012") and _is_pristine(params)
    comparison = comparison_table(numbers, params, is_preset)
    page = render_page(params, [(s, results[s.name]) for s in chosen], comparison, quick)
    index = out / "index.html"
    with _interrupt_deferred():  # a few renames: not to be cut in the middle
        for name in to_publish:
            folder.publish(name)
        write_atomic(out / "tables" / f"{comparison.name}.csv",
                     lambda p: write_csv(p, comparison.columns, comparison.rows))
        write_atomic(index, lambda p: p.write_text(page, encoding="utf-8"))
    seconds = time.perf_counter() - start
    say(f"report: {index} ({seconds:.1f} s)")
    return ReportResult(index=index, computed=[s.name for s in todo],
                        reused=[s.name for s in chosen if s not in todo],
                        comparison=comparison, seconds=seconds)


@contextmanager
def _interrupt_deferred() -> Iterator[None]:
    """Hold a Ctrl-C that arrives inside the block until its end."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield
        return
    caught: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, _frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if caught:
        raise KeyboardInterrupt


def _is_pristine(params: Params) -> bool:
    from ..params import load_params

    return params.digest() == load_params(preset="dibernardo2012").digest()
