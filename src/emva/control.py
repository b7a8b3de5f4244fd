"""The key-on control law (eqs. (16)-(20)) and the catch, as plain values.

These objects only describe the law; the compiled simulator evaluates it.
Build them from a parameter set with :meth:`KeyOnLaw.from_params`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

from .errors import ParameterError

__all__ = ["Catch", "Kickoff", "KeyOnLaw", "OPEN_LOOP"]

Stop = Literal["open", "closed"]


def _check(name: str, value: float, lo: float = 0.0) -> float:
    value = float(value)
    if not math.isfinite(value) or value < lo:
        raise ParameterError(f"{name} = {value:g}: expected a finite number >= {lo:g}")
    return value


@dataclass(frozen=True)
class Kickoff:
    """Open-loop pulse(s) that start the motion from rest (eq. (20)).

    ``pulses = 2`` adds a second pulse of opposite sign right after the
    first, each ``duration`` long.
    """

    duration: float
    force: float
    direction: Stop = "open"
    pulses: int = 1

    def __post_init__(self) -> None:
        _check("control.kickoff_time", self.duration)
        _check("control.kickoff_force", self.force)
        if self.direction not in ("open", "closed"):
            raise ParameterError(
                f"control.kickoff_direction = {self.direction!r}: expected 'open' or 'closed'")
        if self.pulses not in (1, 2):
            raise ParameterError(f"control.kickoff_pulses = {self.pulses!r}: expected 1 or 2")

    @property
    def end(self) -> float:
        return self.duration * self.pulses


@dataclass(frozen=True)
class KeyOnLaw:
    """``u = K dz(v)`` saturated to the coil bounds, with optional kick-off.

    ``law = "paper"`` is eq. (16): the sign of the velocity. ``law =
    "energy"`` brakes when the energy exceeds ``E*`` (the energy of rest at
    the target stop) and slides on ``E = E*`` while friction can be
    cancelled. ``eps > 0`` is the dead zone of eq. (18)-(19). With
    ``saturate = False`` the bounds of eq. (17) are ignored (an idealisation
    for analysis and tests).
    """

    K: float
    law: Literal["paper", "energy", "none"] = "paper"
    eps: float = 0.0
    kickoff: Kickoff | None = None
    saturate: bool = True

    def __post_init__(self) -> None:
        _check("control.K", self.K)
        _check("control.eps", self.eps)
        if self.law not in ("paper", "energy", "none"):
            raise ParameterError(f"control.law = {self.law!r}: expected 'paper' or 'energy'")

    @classmethod
    def from_params(cls, params, *, kickoff: bool = True, **changes) -> KeyOnLaw:
        c = params.control
        kick = None
        if kickoff and c["kickoff_time"] > 0 and c["kickoff_force"] > 0:
            kick = Kickoff(c["kickoff_time"], c["kickoff_force"], c["kickoff_direction"],
                           c["kickoff_pulses"])
        law = cls(K=c["K"], law=c["law"], eps=c["eps"], kickoff=kick)
        return replace(law, **changes) if changes else law

    def with_gain(self, K: float) -> KeyOnLaw:
        return replace(self, K=K)


#: No control at all: the free (open-loop) valve.
OPEN_LOOP = KeyOnLaw(K=0.0, law="none", saturate=False)


@dataclass(frozen=True)
class Catch:
    """Feed-forward catch: after entering the target, the key-on law stops
    and the coil at ``stop`` is driven with ``current`` (A)."""

    current: float
    stop: Stop = "open"

    def __post_init__(self) -> None:
        _check("control.catch_current", self.current)

    @classmethod
    def from_params(cls, params) -> Catch:
        current = min(params["control.catch_current"], params["magnet.Imax"])
        return cls(current, params["target.stop"])
