"""Shared figure set-up: a non-interactive backend and saving by suffix."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

MM = 1e3  # metres to millimetres on axes


def new_figure(nrows: int = 1, ncols: int = 1, *, width: float = 10.0, height: float = 4.0,
               **kw):
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height), layout="constrained", **kw)
    return fig, axes


def save_figure(fig, path: str | Path | None):
    if path is not None:
        fig.savefig(Path(path), dpi=130)
        plt.close(fig)
    return fig


# Fixed file metadata and SVG ids: the same figure gives the same bytes in
# every run (matplotlib otherwise stamps the date and salts the ids at random).
_REPRODUCIBLE_METADATA = {".svg": {"Date": None}, ".pdf": {"CreationDate": None}}


def write_reproducible(fig, path: str | Path, *, dpi: float) -> None:
    """Save ``fig`` to ``path`` so that equal figures give equal files."""
    path = Path(path)
    with matplotlib.rc_context({"svg.hashsalt": "emva"}):
        fig.savefig(path, dpi=dpi, metadata=_REPRODUCIBLE_METADATA.get(path.suffix),
                    format=path.suffix.lstrip(".") or None)


def close_figure(fig) -> None:
    plt.close(fig)
