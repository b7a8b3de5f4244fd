"""The digital implementation and virtual test bench (Appendix A, Figs. 15-20).

A sampled control task (zero-order hold) closes the loop through the
measurement chain (laser sensor, velocity estimator, dead zone, kick-off)
and the actuation chain (force-to-current inversion, hysteresis current
controllers, coils from a 12 V supply), while the plant between samples
stays exact. See ``docs/digital.md``. The analyses run on the bench (key-on,
sweeps, comparison with the ideal diagram) are in :mod:`emva.bench`.
"""

from typing import Any

from .actuator import CoilModel, ForceTable
from .chain import DigitalChain
from .loop import DigitalEventLog, DigitalLoop, DigitalOptions, DigitalTrajectory, simulate_digital
from .sensor import EstimatorDelay, SensorModel, VelocityEstimator

__all__ = [
    "CoilModel", "DigitalChain", "DigitalEventLog", "DigitalLoop", "DigitalOptions",
    "DigitalTrajectory", "EstimatorDelay", "ForceTable", "SensorModel", "VelocityEstimator",
    "simulate_digital",
]

# Names of the bench analyses, which moved to emva.bench: still found here, on
# first use, by code written against the old place.
_MOVED = frozenset({
    "ConvergenceStudy", "DiagramComparison", "DigitalKeyOnResult", "compare_diagrams",
    "convergence_to_ideal", "diagram_landmarks", "digital_keyon", "digital_keyon_many",
    "digital_sweep", "landmark_shifts",
})


def __getattr__(name: str) -> Any:
    if name in _MOVED:
        from .. import bench

        return getattr(bench, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
