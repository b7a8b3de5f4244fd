"""Where independent tasks run: here, on local processes, or on dask.

Every runner has ``map(fn, items, *, stage=None) -> list`` in the order of
``items``, ``completed(...)`` yielding ``(index, result)`` as tasks finish,
and is a context manager. Tasks are deterministic (random draws happen in the
caller, from the seed), so the runner never changes a result, only the wall
time. Each batch is a stage of the runner's :class:`~emva.progress.Progress`,
which counts every finished task and records the stage times.

Interrupts: local workers ignore SIGINT (a terminal sends it to the whole
process group), so the first Ctrl-C reaches only this process; the runner
then cancels what is pending, terminates its workers (or closes the dask
client) and lets the ``KeyboardInterrupt`` go on. Further Ctrl-C during that
clean-up are ignored, so it always completes.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import contextmanager
from typing import Any

from .errors import EmvaInputError
from .progress import Progress

__all__ = ["DaskRunner", "LocalRunner", "Runner", "SerialRunner", "default_workers",
           "make_runner", "serial"]

#: seconds to wait for a dask scheduler before giving up
CONNECT_TIMEOUT = 3.0


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class _Timed:
    """``fn(item)`` with the seconds it ran (measured where it ran)."""

    def __init__(self, fn: Callable[[Any], Any]) -> None:
        self.fn = fn

    def __call__(self, item: Any) -> tuple[float, Any]:
        t0 = time.perf_counter()
        result = self.fn(item)
        return time.perf_counter() - t0, result


def _ignore_sigint() -> None:
    """Worker start-up: the parent handles Ctrl-C and terminates the workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


@contextmanager
def _sigint_blocked():
    """Hold SIGINT while workers are forked, so none is born with the default
    handler; a Ctrl-C meanwhile is delivered here right after."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextmanager
def _shielded():
    """Ignore further Ctrl-C while the clean-up after the first one runs."""
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        yield
    finally:
        if main:
            signal.signal(signal.SIGINT, old)


class Runner:
    """Common part: batches as progress stages, results in order."""

    workers: int = 1

    def __init__(self, progress: Progress | None = None) -> None:
        self.progress = progress if progress is not None else Progress(quiet=True)

    @property
    def timings(self) -> dict[str, float]:
        """Seconds per stage (wall time) and per part (summed task time)."""
        return self.progress.timings

    def completed(self, fn: Callable[[Any], Any], items: Sequence[Any], *,
                  stage: str | None = None, parts: Sequence[str] | None = None
                  ) -> Iterator[tuple[int, Any]]:
        """``(index, fn(items[index]))`` as each task finishes.

        ``stage`` names the batch (default ``tasks``); ``parts`` optionally
        names the sub-stage of each item, whose summed task times are
        recorded too.
        """
        items = list(items)
        if parts is not None and len(parts) != len(items):
            raise ValueError("parts: expected one name per item")
        if not items:
            return  # nothing to run: no stage to show
        with self.progress.stage(stage or "tasks", len(items), parts=parts) as bar:
            for i, seconds, result in self._run(_Timed(fn), items):
                bar.advance(part=parts[i] if parts is not None else None, seconds=seconds)
                yield i, result

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any], *,
            stage: str | None = None, parts: Sequence[str] | None = None) -> list[Any]:
        """``[fn(item) for item in items]``, run by this runner."""
        items = list(items)
        out: list[Any] = [None] * len(items)
        for i, result in self.completed(fn, items, stage=stage, parts=parts):
            out[i] = result
        return out

    def _run(self, fn: _Timed, items: list) -> Iterator[tuple[int, float, Any]]:
        for i, item in enumerate(items):
            seconds, result = fn(item)
            yield i, seconds, result

    def close(self) -> None:
        """Release the workers after the work is done."""

    def terminate(self) -> None:
        """Stop at once: pending work is dropped, workers are stopped."""
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *_exc) -> None:
        if exc_type is None:
            self.close()
        else:
            self.terminate()


class SerialRunner(Runner):
    """Runs every task in this process, in order."""

    workers = 1


class LocalRunner(Runner):
    """A pool of local processes (one per core by default).

    The pool starts by ``fork`` while this process runs a single thread (the
    compiled simulator is then inherited, not reloaded) and by ``forkserver``
    otherwise. A single task, or one worker, runs here without a pool.
    """

    def __init__(self, workers: int | None = None, *, progress: Progress | None = None):
        super().__init__(progress)
        self.workers = default_workers() if workers is None else int(workers)
        if self.workers < 1:
            raise EmvaInputError(f"workers = {workers}: expected at least 1")
        self._pool: ProcessPoolExecutor | None = None

    def _executor(self) -> ProcessPoolExecutor:
        if self._pool is None:
            methods = multiprocessing.get_all_start_methods()
            method = ("fork" if "fork" in methods and threading.active_count() == 1
                      else "forkserver" if "forkserver" in methods else "spawn")
            # sized for the runner, not the batch: later batches reuse the
            # (warm) workers
            self._pool = ProcessPoolExecutor(max_workers=self.workers,
                                             mp_context=multiprocessing.get_context(method),
                                             initializer=_ignore_sigint)
        return self._pool

    def _run(self, fn, items):
        if self.workers == 1 or len(items) <= 1:
            yield from super()._run(fn, items)
            return
        try:
            with _sigint_blocked():
                pool = self._executor()
                pending = {pool.submit(fn, item): i for i, item in enumerate(items)}
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=pending.__getitem__):
                    i = pending.pop(fut)
                    seconds, result = fut.result()
                    yield i, seconds, result
        except BaseException:
            # an interrupt, a failed task or an abandoned iteration: nothing
            # of this batch may keep running
            self.terminate()
            raise

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def terminate(self) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        with _shielded():
            procs = list((getattr(pool, "_processes", None) or {}).values())
            # shutdown() forgets the manager thread: keep it to join it below,
            # so that it has closed its pipes before the interpreter exits
            manager = getattr(pool, "_executor_manager_thread", None)
            pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                p.terminate()
            for p in procs:
                p.join(timeout=2.0)
                if p.is_alive():  # pragma: no cover - SIGTERM ignored
                    p.kill()
                    p.join(timeout=1.0)
            if manager is not None:
                manager.join(timeout=3.0)


class DaskRunner(Runner):
    """Tasks on a dask.distributed cluster at ``address`` (``tcp://host:port``)."""

    def __init__(self, address: str, *, timeout: float = CONNECT_TIMEOUT,
                 progress: Progress | None = None):
        super().__init__(progress)
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - a declared dependency
            raise EmvaInputError("a scheduler needs dask.distributed: pip install "
                                 "'dask[distributed]'") from None
        try:
            self._client = Client(address, timeout=timeout)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise EmvaInputError(f"scheduler {address}: cannot connect ({why})") from None
        info = self._client.scheduler_info()
        self.workers = max(1, sum(w.get("nthreads", 1) for w in info["workers"].values()))
        self.address = address

    def _run(self, fn, items):
        from distributed import as_completed

        futures = self._client.map(fn, items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut, (seconds, result) in as_completed(futures, with_results=True):
                yield index[fut.key], seconds, result
        except BaseException:
            with _shielded():
                self._client.cancel(futures)
            raise

    def close(self) -> None:
        if self._client is not None:
            with _shielded():
                self._client.close(timeout=CONNECT_TIMEOUT)
            self._client = None

    def terminate(self) -> None:
        self.close()


def serial(runner: Runner | None) -> Runner:
    """``runner``, or one that runs here (the default of the library)."""
    return runner if runner is not None else SerialRunner()


def make_runner(workers: int | None = None, scheduler: str | None = None, *,
                progress: Progress | None = None) -> Runner:
    """``scheduler`` (an address) wins; else ``workers`` local processes
    (default: every core); ``workers = 1`` runs here. An unreachable
    scheduler is refused here, before any work."""
    if workers is not None and int(workers) < 1:
        raise EmvaInputError(f"workers = {workers}: expected at least 1")
    if scheduler:
        return DaskRunner(scheduler, progress=progress)
    if workers == 1:
        return SerialRunner(progress)
    return LocalRunner(workers, progress=progress)
