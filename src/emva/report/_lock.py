"""One writer per output folder: ``DIR/.lock``, held while a report writes there.

The lock is an advisory ``flock`` on the file, which the system releases when
its holder ends in any way (even killed), so a lock left by a dead run is
stale by construction and is taken over. The file holds the owner's pid,
host and start time, so a refused run can say who holds it.
"""

from __future__ import annotations

import fcntl
import os
import socket
import time
from datetime import UTC, datetime
from pathlib import Path

from ..errors import EmvaInputError

__all__ = ["FolderBusyError", "FolderLock"]


class FolderBusyError(EmvaInputError):
    """Another report is writing into the same output folder."""


class FolderLock:
    """Context manager holding ``folder/.lock``; ``wait`` seconds before refusing."""

    def __init__(self, folder: str | Path, *, wait: float = 0.0, poll: float = 0.2):
        self.path = Path(folder) / ".lock"
        self.wait = wait
        self.poll = poll
        self._fd: int | None = None
        self.stale_owner: str | None = None  # the dead run whose lock was taken over

    def __enter__(self) -> FolderLock:
        deadline = time.monotonic() + self.wait
        while True:
            fd = self._open()
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = _read_owner(fd)
                os.close(fd)
                if time.monotonic() >= deadline:
                    raise FolderBusyError(
                        f"{self.path.parent}: another emva report ({owner or 'unknown owner'}) "
                        "is writing into this folder; wait for it to finish or choose "
                        "another output folder") from None
                time.sleep(self.poll)
                continue
            # the holder before us may have removed the file after we opened it
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            self.stale_owner = _read_owner(fd) or None
            os.ftruncate(fd, 0)
            os.write(fd, (f"pid {os.getpid()} on {socket.gethostname()}, started "
                          f"{datetime.now(UTC):%Y-%m-%d %H:%M:%S} UTC\n").encode())
            self._fd = fd
            return self

    def _open(self) -> int:
        try:
            return os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise EmvaInputError(f"{self.path.parent}: cannot write into the output folder "
                                 f"({exc.strerror})") from None

    def __exit__(self, *exc) -> None:
        if self._fd is None:
            return
        # remove while still holding it: a waiter that opened the old file sees
        # it was removed (inode check above) and opens the new one
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass
        os.close(self._fd)
        self._fd = None


def _read_owner(fd: int) -> str:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        return os.read(fd, 200).decode(errors="replace").strip()
    except OSError:
        return ""
