"""Robustness of the catch: a seeded Monte Carlo of landings over uncertain valves.

:func:`landing_monte_carlo` draws valves around a parameter set (friction
``Fc, Fs, b`` each within ``±friction``; springs ``k`` and mass ``m``
within ``±spring_mass``; coil resistance within ``±resistance``; supply
voltage uniform in ``supply``), runs the key-on and the catch of each on
the ideal loop or the virtual bench, and gives the probability that the
contact speed stays at or below ``landing.v_target`` (a held landing) with
its Wilson 95 % band. The draws are made in the caller from the seed, so
any number of workers gives the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError
from .params import Params
from .runner import Runner, serial

__all__ = ["LandingMonteCarlo", "landing_monte_carlo"]


@dataclass(frozen=True)
class LandingMonteCarlo:
    """Per-sample contact speed and verdict of :func:`landing_monte_carlo`."""

    v_contact: np.ndarray  # m/s, NaN when the stop was not reached
    soft: np.ndarray  # bool: held with v_contact <= v_target
    samples: dict[str, np.ndarray]  # the drawn parameter values, one array per key
    seed: int
    v_target: float
    kind: str
    chain: str
    settings: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.soft.size)

    @property
    def probability(self) -> float:
        return float(self.soft.mean()) if self.n else math.nan

    @property
    def band(self) -> tuple[float, float]:
        return wilson_band(int(self.soft.sum()), self.n)

    def to_dict(self) -> dict:
        lo, hi = self.band
        finite = self.v_contact[np.isfinite(self.v_contact)]
        return {"kind": self.kind, "chain": self.chain, "n": self.n, "seed": self.seed,
                "v_target": self.v_target, "probability": self.probability,
                "band_95": [lo, hi],
                "v_contact_median": float(np.median(finite)) if finite.size else None,
                "v_contact_max": float(finite.max()) if finite.size else None,
                "settings": self.settings}


def wilson_band(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n`` (exact ends at 0 and n)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (0.0 if k == 0 else centre - half), (1.0 if k == n else centre + half)


def _draw(params: Params, n: int, seed: int, friction: float, spring_mass: float,
          resistance: float, supply: tuple[float, float]) -> list[dict]:
    # one row of uniforms per valve, drawn in order: the first m valves of a run of n
    # are those of a run of m (a smaller run is a prefix of a larger one)
    u = np.random.default_rng(seed).uniform(size=(n, 7))
    spread = {"friction.Fc": friction, "friction.Fs": friction, "friction.b": friction,
              "plant.k": spring_mass, "plant.m": spring_mass, "coil.R": resistance}
    draws = []
    for row in u:
        d = {key: params[key] * (1 - rel + 2 * rel * row[c])
             for c, (key, rel) in enumerate(spread.items())}
        d["friction.Fs"] = max(d["friction.Fs"], d["friction.Fc"])  # Fs stays >= Fc
        d["coil.V"] = supply[0] + (supply[1] - supply[0]) * row[6]
        draws.append({key: float(v) for key, v in d.items()})
    return draws


def _one(args: tuple) -> tuple[float, bool]:
    params, changes, K, kind, digital = args
    from .digital import digital_keyon
    from .keyon import keyon

    valve = params.replace(changes)
    run = digital_keyon if digital else keyon
    r = run(valve, K, landing=kind, keep_trajectory=False)
    if r.landing is None:
        return math.nan, False
    return float(r.landing.v_contact), bool(r.landing.soft)


def landing_monte_carlo(params: Params, n: int = 1000, *, seed: int = 0, K: float | None = None,
                        kind: str = "soft", digital: bool = True, friction: float = 0.2,
                        spring_mass: float = 0.05, resistance: float = 0.1,
                        supply: tuple[float, float] = (10.0, 14.0),
                        runner: Runner | None = None) -> LandingMonteCarlo:
    """``n`` seeded landings over drawn valves (see the module docstring), the
    landings as tasks of ``runner`` (default: here, one after the other)."""
    if n < 1:
        raise ParameterError(f"n = {n}: expected at least one sample")
    for name, rel in (("friction", friction), ("spring_mass", spring_mass),
                      ("resistance", resistance)):
        if not 0 <= rel < 1:
            raise ParameterError(f"{name} = {rel:g}: expected a fraction in [0, 1)")
    if not 0 < supply[0] <= supply[1]:
        raise ParameterError(f"supply = {supply}: expected 0 < low <= high volts")
    K = params["control.K"] if K is None else float(K)
    draws = _draw(params, n, seed, friction, spring_mass, resistance, supply)
    jobs = [(params, d, K, kind, digital) for d in draws]
    out = serial(runner).map(_one, jobs, stage="landings")
    v = np.array([o[0] for o in out])
    soft = np.array([o[1] for o in out], dtype=bool)
    samples = {key: np.array([d[key] for d in draws]) for key in draws[0]}
    settings = {"K": K, "friction": friction, "spring_mass": spring_mass,
                "resistance": resistance, "supply": list(supply)}
    return LandingMonteCarlo(v, soft, samples, seed, params["landing.v_target"], kind,
                             "digital" if digital else "ideal", settings)
