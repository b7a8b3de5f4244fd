"""Closed-loop bifurcation analysis against the gain (paper §V-A, Fig. 7, Table III).

* brute force: :func:`sweep` / :func:`run_chain` (forward and backward, state
  continuation, Poincaré points in a tidy :class:`PoincareTable`);
* equilibria: :func:`equilibrium_set` (closed form) and
  :func:`check_equilibrium_set` (the simulator's verdict);
* cycles: :class:`ReturnMap` on ``{v = 0, x > x0}``, :func:`find_cycle`,
  :func:`continue_cycles` (pseudo-arclength through folds);
* the describing-function estimate: :func:`describing_function_estimate`;
* landmarks with brackets: :func:`analyse_orbits` (fold, sliding, Hopf,
  grazing, target entry, regions I-IV, separatrix);
* all of it per current limit: :func:`bifurcation_analysis`;
* phase portraits: :func:`phase_portraits`;
* scenarios (:class:`Scenario`) and the brute-force judge :func:`classify_gain`;
* the design atlas: :func:`design_atlas` (landmarks continued in a second
  parameter, band, robust gain, codimension-two points) and
  :func:`brute_force_map` (resumable Parquet store).

Tasks run through a runner (:func:`emva.runner.make_runner`): here by
default, on local processes or on dask.distributed.
"""

from .atlas import CURVES, AtlasOptions, AtlasResult, LandmarkCurve, design_atlas
from .atlas_map import AtlasMap, brute_force_map
from .brute import BruteOptions, CellClass, classify_gain
from .continuation import BranchEnd, ContinuationOptions, CycleBranch, continue_cycles
from .cycles import Cycle, CycleNotFound, find_cycle
from .describing import (
                         DescribingFunctionCycle,
                         DescribingFunctionEstimate,
                         describing_function_estimate,
)
from .equilibria import EquilibriumCheck, EquilibriumSet, check_equilibrium_set, equilibrium_set
from .landmarks import Landmark, Region
from .orbits import OrbitAnalysis, OrbitOptions, analyse_orbits
from .portrait import PhasePortrait, PortraitOrbit, phase_portraits
from .returnmap import Crossing, ReturnMap, ReturnPoint
from .scenario import BranchReading, Scenario
from .second import SecondParameter
from .separatrix import Separatrix, edge_orbit
from .study import BifurcationDiagram, BifurcationStudy, bifurcation_analysis
from .sweep import ChainResult, SweepOptions, SweepResult, run_chain, sweep
from .table import PoincareTable

__all__ = [
    "CURVES", "AtlasMap", "AtlasOptions", "AtlasResult", "BranchReading", "BruteOptions",
    "CellClass", "LandmarkCurve", "Scenario", "SecondParameter", "brute_force_map",
    "classify_gain", "design_atlas",
    "BifurcationDiagram", "BifurcationStudy", "BranchEnd", "ChainResult", "ContinuationOptions",
    "Crossing", "Cycle", "CycleBranch", "CycleNotFound",
    "DescribingFunctionCycle", "DescribingFunctionEstimate", "EquilibriumCheck",
    "EquilibriumSet", "KeyOnFrictionNonlinearity", "Landmark", "OrbitAnalysis",
    "OrbitOptions", "PhasePortrait", "PoincareTable", "PortraitOrbit", "Region", "ReturnMap",
    "ReturnPoint", "Separatrix", "SweepOptions", "SweepResult",
    "analyse_orbits", "bifurcation_analysis", "check_equilibrium_set", "continue_cycles",
    "describing_function_estimate", "edge_orbit", "equilibrium_set", "find_cycle",
    "phase_portraits", "plant_transfer_function", "run_chain", "sweep",
]


def __getattr__(name: str):
    # python-control takes seconds to import: its objects load on first use
    if name in ("KeyOnFrictionNonlinearity", "plant_transfer_function"):
        from . import describing_control

        return getattr(describing_control, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
