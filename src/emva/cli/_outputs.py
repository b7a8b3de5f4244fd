"""Writing results only after success, each file replaced atomically.

Kept for command modules written against it; new code uses
:func:`emva._files.atomic_output` directly.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from .._files import atomic_output, write_text_atomic

__all__ = ["save_atomic", "write_text_atomic"]


def save_atomic(path: Path, draw: Callable[[Path], object]) -> None:
    """``draw(tmp)`` writes a file of the same suffix; it then replaces ``path``."""
    with atomic_output(path) as tmp:
        draw(tmp)
