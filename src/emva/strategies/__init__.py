"""Key-on strategies head to head: the paper's law, the energy law, resonance
excitation and the current-limit bound (docs/strategies.md)."""

from .compare import (
    StrategyComparison,
    compare_strategies,
    default_strategies,
    detuning_sweep,
    strategy_monte_carlo,
    time_energy_front,
)
from .energy import ENERGY_KIND, keyon_supply_energy
from .laws import UNBOUNDED, BoundLaw, ResonanceLaw, natural_frequency
from .run import Strategy, StrategyRun, run_strategy

__all__ = [
    "ENERGY_KIND", "UNBOUNDED", "BoundLaw", "ResonanceLaw", "Strategy", "StrategyComparison",
    "StrategyRun", "compare_strategies", "default_strategies", "detuning_sweep",
    "keyon_supply_energy", "natural_frequency", "run_strategy", "strategy_monte_carlo",
    "time_energy_front",
]
