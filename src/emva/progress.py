"""Progress of long runs on stderr, and the time each stage took.

A :class:`Progress` is handed to the runner (:func:`emva.runner.make_runner`),
which opens one stage per batch of tasks and counts every finished task. On
a terminal each running stage is a live line (stage, done/total, elapsed,
time left); when the stream is not a terminal (a log, a pipe) a stage gives
one line when it starts and one when it ends, with its time; ``quiet`` shows
nothing. In every case :attr:`Progress.timings` records the seconds of each
stage, for the ``timings`` of a command's JSON.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Sequence
from typing import TextIO

__all__ = ["Progress", "Stage"]


#: the live line: no bar graphic, so the parts fit on an 80-column terminal
_LIVE_FORMAT = ("{desc}: {percentage:3.0f}% {n_fmt}/{total_fmt} {unit}s "
                "[{elapsed}<{remaining}]{postfix}")


#: seconds before a live line appears: a stage quicker than that shows nothing
_LIVE_DELAY = 0.5


def _width(stream: TextIO) -> int:
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):
        return 0


class Stage:
    """One named batch of ``total`` tasks (or other ``unit``); ``parts``
    optionally names the sub-stage of each task (the live line shows how
    far each is, the plain lines say when each ends). Use as a context
    manager."""

    def __init__(self, progress: Progress, name: str, total: int, unit: str = "task",
                 parts: Sequence[str] | None = None) -> None:
        self.progress = progress
        self.name = name
        self.total = int(total)
        self.done = 0
        self._left: dict[str, int] = {}
        for p in parts or ():
            self._left[p] = self._left.get(p, 0) + 1
        self._part_total = dict(self._left)
        # parts are shown when they group tasks (a part per task, as the
        # report's sections, would only repeat the count)
        self._show_parts = 0 < len(self._left) < self.total
        self._start = time.perf_counter()
        self._bar = None
        progress._open.add(name)
        if progress.live:
            from tqdm import tqdm

            # no monitor thread: while this process runs a single thread the
            # runner's pool starts by fork (see emva.runner.LocalRunner)
            tqdm.monitor_interval = 0
            # a terminal that reports no size (0 x 0) would hide the line
            sized = _width(progress.stream) > 0
            self._bar = tqdm(total=self.total, desc=name, file=progress.stream, unit=unit,
                             leave=True, dynamic_ncols=sized, ncols=None if sized else 80,
                             nrows=None if sized else 24, mininterval=0.2,
                             bar_format=_LIVE_FORMAT, delay=_LIVE_DELAY)
        elif not progress.quiet:
            progress.message(f"[{name}] {self.total} {unit}{'s' * (self.total != 1)}...")

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self._start

    def advance(self, n: int = 1, *, part: str | None = None, seconds: float = 0.0) -> None:
        """``n`` more tasks finished; ``part`` names their sub-stage and
        ``seconds`` the time they ran (added to that sub-stage's timing)."""
        self.done += n
        if part is not None:
            t = self.progress.timings
            t[part] = t.get(part, 0.0) + seconds
            if part in self._left:
                self._left[part] -= n
                if (self._left[part] <= 0 and self._show_parts and self._bar is None
                        and not self.progress.quiet):
                    self.progress.message(f"[{self.name}] {part}: done at "
                                          f"{self.elapsed:.1f} s")
        if self._bar is not None:
            if self._show_parts:
                self._bar.set_postfix_str(", ".join(
                    f"{p} {self._part_total[p] - max(k, 0)}/{self._part_total[p]}"
                    for p, k in self._left.items()), refresh=False)
            self._bar.update(n)

    def close(self, completed: bool = True) -> None:
        if self.name not in self.progress._open:
            return  # closed already
        self.progress._open.discard(self.name)
        t = self.progress.timings
        t[self.name] = t.get(self.name, 0.0) + self.elapsed
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif not self.progress.quiet and completed:
            self.progress.message(f"[{self.name}] {self.done}/{self.total} done in "
                                  f"{self.elapsed:.1f} s")

    def __enter__(self) -> Stage:
        return self

    def __exit__(self, exc_type, *_exc) -> None:
        self.close(completed=exc_type is None)


class _Within(Stage):
    """A batch inside an open stage: that stage does the counting (in its
    own units) and the timing; this one only passes."""

    def __init__(self, progress: Progress, name: str, total: int, unit: str = "task",
                 parts: Sequence[str] | None = None) -> None:
        self.progress, self.name, self.total, self.done = progress, name, int(total), 0
        self._start = time.perf_counter()
        self._bar = None

    def advance(self, n: int = 1, *, part: str | None = None, seconds: float = 0.0) -> None:
        self.done += n

    def close(self, completed: bool = True) -> None:
        pass


class Progress:
    """Where progress goes: ``stream`` (stderr), live on a terminal unless
    ``live`` says otherwise; ``quiet`` shows nothing but still times stages."""

    def __init__(self, stream: TextIO | None = None, *, quiet: bool = False,
                 live: bool | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = bool(quiet)
        if live is None:
            isatty = getattr(self.stream, "isatty", None)
            live = bool(isatty and isatty())
        self.live = live and not self.quiet
        self.timings: dict[str, float] = {}
        self._open: set[str] = set()

    def stage(self, name: str, total: int, unit: str = "task",
              parts: Sequence[str] | None = None) -> Stage:
        """A new stage. Stages do not nest: while one is open, the batches
        run inside it count nothing of their own (its owner counts, e.g. per
        generation of a genetic algorithm). A stage of no tasks shows nothing."""
        if self._open or not total:  # nested, or nothing to do: nothing to show
            return _Within(self, name, total, unit, parts)
        return Stage(self, name, total, unit, parts)

    def message(self, text: str) -> None:
        """One line for the user (kept clear of any live line)."""
        if self.quiet:
            return
        if self.live:
            from tqdm import tqdm

            tqdm.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)
