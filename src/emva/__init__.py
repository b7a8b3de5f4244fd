"""emva: key-on control of double-magnet electromechanical valve actuators."""

from .bifurcation import (
    BifurcationDiagram,
    BifurcationStudy,
    Landmark,
    OrbitOptions,
    PoincareTable,
    ReturnMap,
    SweepOptions,
    analyse_orbits,
    bifurcation_analysis,
    phase_portraits,
)
from .control import OPEN_LOOP, Catch, KeyOnLaw, Kickoff
from .digital import (
    DigitalChain,
    DigitalTrajectory,
    digital_keyon,
    digital_sweep,
    simulate_digital,
)
from .errors import DataFileError, EmvaInputError, ParameterError
from .identification import (
    FitOptions,
    GAOptions,
    Identification,
    LaserSensor,
    identify,
    load_free,
    load_onset,
    synth_free,
    synth_onset,
)
from .keyon import KeyOnResult, keyon, keyon_many, natural_rise_time
from .magnet import InverseSquareLaw, TabulatedForceMap, coil_currents, force_law_from_params
from .params import Params, available_presets, load_params
from .robustness import (
    CornerResult,
    MonteCarloResult,
    friction_corners,
    load_distributions,
    monte_carlo,
)
from .sensitivity import SensitivityResult, sensitivity_analysis, sensitivity_index
from .simulate import EventLog, Plant, SimulationOptions, Trajectory, simulate
from .target import TargetRegion
from .tuning import GainInterval, ImpactLimit, TuningResult, tune

__all__ = [
    "OPEN_LOOP", "Catch", "DataFileError", "EmvaInputError", "EventLog", "InverseSquareLaw",
    "KeyOnLaw", "Kickoff", "ParameterError", "Params", "Plant", "SimulationOptions",
    "TabulatedForceMap", "TargetRegion", "Trajectory", "available_presets", "coil_currents",
    "force_law_from_params", "load_params", "simulate",
    "KeyOnResult", "keyon", "keyon_many", "natural_rise_time",
    "CornerResult", "MonteCarloResult", "friction_corners", "load_distributions", "monte_carlo",
    "GainInterval", "ImpactLimit", "TuningResult", "tune",
    "DigitalChain", "DigitalTrajectory", "digital_keyon", "digital_sweep", "simulate_digital",
    "BifurcationDiagram", "BifurcationStudy", "Landmark", "OrbitOptions", "PoincareTable",
    "ReturnMap", "SweepOptions", "analyse_orbits", "bifurcation_analysis", "phase_portraits",
    "FitOptions", "GAOptions", "Identification", "LaserSensor", "identify", "load_free",
    "load_onset", "synth_free", "synth_onset",
    "SensitivityResult", "sensitivity_analysis", "sensitivity_index",
]

__version__ = "0.1.0"
