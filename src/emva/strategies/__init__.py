"""Key-on strategies head to head: the paper's law, the energy law, resonance
excitation and the current-limit bound (docs/strategies.md)."""

from .laws import UNBOUNDED, BoundLaw, ResonanceLaw, natural_frequency

__all__ = ["UNBOUNDED", "BoundLaw", "ResonanceLaw", "natural_frequency"]
