"""emva: key-on control of double-magnet electromechanical valve actuators.

The public API. Names are loaded on first use (PEP 562), so that ``import
emva`` and the command line start fast: the analysis packages pull in numba,
python-control, pygad and matplotlib only when they are needed.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# Two functions share their name with their module: bind them now, because
# importing a submodule sets the package attribute of that name to the module.
from .keyon import keyon as keyon  # noqa: E402
from .simulate import simulate as simulate  # noqa: E402

_EXPORTS: dict[str, tuple[str, ...]] = {
    ".bifurcation": (
        "BifurcationDiagram", "BifurcationStudy", "Landmark", "OrbitOptions", "PoincareTable",
        "ReturnMap", "SweepOptions", "analyse_orbits", "bifurcation_analysis", "phase_portraits",
        "AtlasOptions", "AtlasResult", "brute_force_map", "classify_gain", "design_atlas",
    ),
    ".control": (
        "OPEN_LOOP", "Catch", "KeyOnLaw", "Kickoff",
    ),
    ".bench": (
        "digital_keyon", "digital_sweep",
    ),
    ".digital": (
        "DigitalChain", "DigitalTrajectory", "simulate_digital",
    ),
    ".errors": (
        "DataFileError", "EmvaInputError", "ParameterError",
    ),
    ".identification": (
        "FitOptions", "GAOptions", "Identification", "LaserSensor", "identify", "load_free",
        "load_onset", "synth_free", "synth_onset",
    ),
    ".keyon": (
        "KeyOnResult", "keyon", "keyon_many", "natural_rise_time",
    ),
    ".landing": (
        "LandingLaw", "LandingLimits", "LandingSummary", "LandingTrace", "landing_limits",
        "landing_trace",
    ),
    ".energy": (
        "EnergyAccount", "fixed_gap_coil_energy", "ideal_energy_estimate", "phase_energy",
    ),
    ".magnet": (
        "InverseSquareLaw", "TabulatedForceMap", "coil_currents", "force_law_from_params",
    ),
    ".params": (
        "Params", "available_presets", "load_params",
    ),
    ".progress": (
        "Progress",
    ),
    ".robustness": (
        "CornerResult", "MonteCarloResult", "friction_corners", "load_distributions",
        "monte_carlo",
    ),
    ".runner": (
        "Runner", "make_runner",
    ),
    ".sensitivity": (
        "SensitivityResult", "sensitivity_analysis", "sensitivity_index",
    ),
    ".simulate": (
        "EventLog", "Plant", "SimulationOptions", "Trajectory", "simulate",
    ),
    ".strategies": (
        "BoundLaw", "ResonanceLaw", "Strategy", "StrategyComparison", "compare_strategies",
        "run_strategy",
    ),
    ".target": (
        "TargetRegion",
    ),
    ".tuning": (
        "GainInterval", "ImpactLimit", "TuningResult", "tune",
    ),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}
__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'emva' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

