"""Where independent tasks run: here, on local processes, or on dask.

Every runner has ``map(fn, items) -> list`` in the order of ``items`` and is
a context manager. Tasks are deterministic simulations, so the runner never
changes a result, only the wall time.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Protocol

from ..errors import EmvaInputError

__all__ = ["DaskRunner", "LocalRunner", "Runner", "SerialRunner", "default_workers",
           "make_runner"]


class Runner(Protocol):
    workers: int

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]: ...

    def close(self) -> None: ...

    def __enter__(self) -> Runner: ...

    def __exit__(self, *exc) -> None: ...


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class SerialRunner:
    """Runs every task in this process, in order."""

    workers = 1

    def map(self, fn, items):
        return [fn(item) for item in items]

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class LocalRunner:
    """A pool of local processes (one per core by default).

    The pool starts by ``fork`` while this process runs a single thread (the
    compiled simulator is then inherited, not reloaded) and by ``forkserver``
    otherwise. A single task, or one worker, runs here without a pool.
    """

    def __init__(self, workers: int | None = None):
        self.workers = default_workers() if workers is None else int(workers)
        if self.workers < 1:
            raise EmvaInputError(f"workers = {workers}: expected at least 1")
        self._pool: ProcessPoolExecutor | None = None

    def _executor(self, n: int) -> ProcessPoolExecutor:
        if self._pool is None:
            methods = multiprocessing.get_all_start_methods()
            method = ("fork" if "fork" in methods and threading.active_count() == 1
                      else "forkserver" if "forkserver" in methods else "spawn")
            self._pool = ProcessPoolExecutor(max_workers=min(self.workers, n),
                                             mp_context=multiprocessing.get_context(method))
        return self._pool

    def map(self, fn, items):
        items = list(items)
        if self.workers == 1 or len(items) <= 1:
            return [fn(item) for item in items]
        return list(self._executor(len(items)).map(fn, items))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class DaskRunner:
    """Tasks on a dask.distributed cluster at ``address`` (``tcp://host:port``)."""

    def __init__(self, address: str, *, timeout: float = 10.0):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - a declared dependency
            raise EmvaInputError("a scheduler address needs dask.distributed: pip install "
                                 "'dask[distributed]'") from None
        try:
            self._client = Client(address, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise EmvaInputError(f"scheduler {address}: cannot connect ({exc})") from None
        info = self._client.scheduler_info()
        self.workers = max(1, sum(w.get("nthreads", 1) for w in info["workers"].values()))
        self.address = address

    def map(self, fn, items):
        items = list(items)
        futures = self._client.map(fn, items, pure=False)
        return self._client.gather(futures)

    def close(self) -> None:
        self._client.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def make_runner(workers: int | None = None, scheduler: str | None = None) -> Runner:
    """``scheduler`` (an address) wins; else ``workers`` local processes
    (default: every core); ``workers = 1`` runs here."""
    if scheduler:
        return DaskRunner(scheduler)
    if workers == 1:
        return SerialRunner()
    return LocalRunner(workers)
