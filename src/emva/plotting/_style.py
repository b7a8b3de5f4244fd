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
