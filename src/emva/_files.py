"""Writing an output file whole or not at all.

:func:`atomic_output` hands out a temporary name in the destination's folder
(same suffix, so writers that choose the format by suffix still work) and
renames it over the destination only when the writer has finished. An error
or an interrupt in between leaves no partial file and leaves an earlier file
of that name as it was. The rename is atomic because both names are on one
file system.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_output", "write_text_atomic"]


@contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """``with atomic_output(path) as tmp:`` write ``tmp``; on success it becomes ``path``.

    1. ``tmp`` lies in ``path``'s folder and ends in ``path``'s suffix.
    2. If the block raises (``KeyboardInterrupt`` included), ``tmp`` is removed
       and ``path`` is untouched.
    3. If the block ends normally, ``tmp`` replaces ``path`` in one rename.
    """
    target = Path(path)
    fd, name = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=f".partial{target.suffix}",
                                dir=target.parent if str(target.parent) else ".")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic_output`."""
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
