"""The digital implementation and virtual test bench (Appendix A, Figs. 15-20).

A sampled control task (zero-order hold) closes the loop through the
measurement chain (laser sensor, velocity estimator, dead zone, kick-off)
and the actuation chain (force-to-current inversion, hysteresis current
controllers, coils from a 12 V supply), while the plant between samples
stays exact. See ``docs/digital.md``.
"""

from .actuator import CoilModel, ForceTable
from .chain import DigitalChain
from .compare import (
    ConvergenceStudy,
    DiagramComparison,
    compare_diagrams,
    convergence_to_ideal,
    diagram_landmarks,
    landmark_shifts,
)
from .keyon import DigitalKeyOnResult, digital_keyon, digital_keyon_many
from .loop import DigitalEventLog, DigitalLoop, DigitalOptions, DigitalTrajectory, simulate_digital
from .sensor import EstimatorDelay, SensorModel, VelocityEstimator
from .sweep import digital_sweep

__all__ = [
    "CoilModel", "ConvergenceStudy", "DiagramComparison", "DigitalChain", "DigitalEventLog",
    "DigitalKeyOnResult", "DigitalLoop", "DigitalOptions", "DigitalTrajectory",
    "EstimatorDelay", "ForceTable", "SensorModel", "VelocityEstimator", "compare_diagrams",
    "convergence_to_ideal", "diagram_landmarks", "digital_keyon", "digital_keyon_many",
    "digital_sweep", "landmark_shifts", "simulate_digital",
]
