"""Analyses on the virtual test bench (Appendix A, Figs. 15-20).

The bench itself -- the sampled loop, the measurement and actuation chains --
is a simulator (:mod:`emva.digital`); what is computed with it lives here,
beside the ideal analyses: the key-on manoeuvre through the bench
(:func:`digital_keyon`), bench sweeps on the Poincaré section
(:func:`digital_sweep`) and their comparison with the ideal diagram
(:func:`compare_diagrams`, :func:`convergence_to_ideal`). See ``docs/digital.md``.
"""

from .compare import (
    ConvergenceStudy,
    DiagramComparison,
    compare_diagrams,
    convergence_to_ideal,
    diagram_landmarks,
    landmark_shifts,
)
from .keyon import DigitalKeyOnResult, digital_keyon, digital_keyon_many
from .sweep import digital_sweep

__all__ = [
    "ConvergenceStudy", "DiagramComparison", "DigitalKeyOnResult", "compare_diagrams",
    "convergence_to_ideal", "diagram_landmarks", "digital_keyon", "digital_keyon_many",
    "digital_sweep", "landmark_shifts",
]
