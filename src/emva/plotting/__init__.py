"""Figures. Compute lives elsewhere; these functions only draw results.

Every function takes a result object, draws it on a new figure, writes it
to ``path`` when given (PNG, SVG or PDF by suffix) and returns the figure.
"""

from ._style import save_figure
from .trajectory import plot_trajectory

__all__ = ["plot_trajectory", "save_figure"]
