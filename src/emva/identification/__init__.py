"""Parameter identification from measured free oscillations (§III-E).

Load a record (:func:`load_free`, :func:`load_onset`) or make one
(:func:`synth_free`, :func:`synth_onset`), then :func:`identify` fits the
friction parameters with a genetic algorithm and Levenberg-Marquardt and
returns an :class:`Identification`: values, standard errors, correlations,
profiles of ``J``, identifiability warnings and the fitted parameter set.
"""

from .data import FreeRecord, OnsetRecord, OnsetRun, load_free, load_onset
from .fit import FitOptions, GAOptions, identify
from .model import FreeExperiment, OnsetExperiment
from .result import FittedParameter, Identification, StageReport
from .sensor import LaserSensor, default_gains, synth_free, synth_onset
from .uncertainty import Profile

__all__ = [
    "FitOptions", "FittedParameter", "FreeExperiment", "FreeRecord", "GAOptions",
    "Identification", "LaserSensor", "OnsetExperiment", "OnsetRecord", "OnsetRun", "Profile",
    "StageReport", "default_gains", "identify", "load_free", "load_onset", "synth_free",
    "synth_onset",
]
