"""Writing results only after success, each file replaced atomically."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from ..identification.data import write_atomic

__all__ = ["save_atomic", "write_text_atomic"]


def save_atomic(path: Path, draw: Callable[[Path], object]) -> None:
    """``draw(tmp)`` writes a file of the same suffix; it then replaces ``path``.

    An existing ``path`` is left as it was if drawing fails.
    """
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    try:
        draw(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: Path, text: str) -> None:
    write_atomic(path, text)
