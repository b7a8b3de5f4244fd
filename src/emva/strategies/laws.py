"""Key-on strategies as control laws both simulators accept.

Each strategy is a :class:`~emva.control.KeyOnLaw` (so :func:`emva.simulate`
and :func:`emva.digital.simulate_digital` take it as they are):

* the paper's law ``u = K sgn(v)`` and the energy-regulating law: plain
  :class:`~emva.control.KeyOnLaw` objects;
* :class:`ResonanceLaw` -- open-loop resonance excitation: the two coils
  take turns with a square force of amplitude ``F_r`` at ``f_drive``;
* :class:`BoundLaw` -- the current-limit bound: ``u`` at the coil bound in
  the direction of ``v`` until the energy suffices to reach ``Omega``, then
  the energy law holds it.

The kernels read the two new laws through ``kernel_slots``: the slots of
the control array each law fills itself, named as in the kernels' layouts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ..control import KeyOnLaw, Kickoff
from ..errors import ParameterError
from ..params import Params
from ..target import TargetRegion

__all__ = ["BoundLaw", "ResonanceLaw", "UNBOUNDED", "natural_frequency"]

Stop = Literal["open", "closed"]

#: a force request (N) above every coil bound: the coils give all they can
UNBOUNDED = 1e9


def natural_frequency(params: Params) -> float:
    """``sqrt(k / m) / (2 pi)`` (Hz), the undamped armature on its springs."""
    return math.sqrt(params["plant.k"] / params["plant.m"]) / (2.0 * math.pi)


def _finite(name: str, value: float, lo: float, hi: float, *, lo_open: bool = False,
            hi_open: bool = False) -> None:
    ok = math.isfinite(value) and (value > lo if lo_open else value >= lo) and (
        value < hi if hi_open else value <= hi)
    if not ok:
        left, right = "(" if lo_open else "[", ")" if hi_open else "]"
        raise ParameterError(f"{name} = {value:g}: expected a number in {left}{lo:g}, {hi:g}"
                             f"{right}")


@dataclass(frozen=True)
class ResonanceLaw(KeyOnLaw):
    """Open-loop resonance excitation (no feedback, no kick-off).

    ``K`` is the amplitude ``F_r`` (N) of the requested square force,
    saturated at the coil bounds like every law; ``frequency`` (Hz) the drive
    frequency; ``duty`` the fraction of each half period a coil is on;
    ``phase`` the wave's phase at ``t = 0`` as a fraction of its period;
    ``direction`` the stop the first half wave pulls towards. The simulators
    switch it at exact instants (time events) on the ideal loop, at the
    control task's samples on the bench.
    """

    law: str = "resonance"  # type: ignore[assignment]
    frequency: float = 0.0
    duty: float = 1.0
    phase: float = 0.0
    direction: Stop = "open"

    def __post_init__(self) -> None:
        _finite("strategies.resonance_force", self.K, 0.0, 1e12)
        _finite("resonance frequency", self.frequency, 0.0, 1e6, lo_open=True)
        _finite("strategies.resonance_duty", self.duty, 0.0, 1.0, lo_open=True)
        _finite("strategies.resonance_phase", self.phase, 0.0, 1.0, hi_open=True)
        if self.law != "resonance" or self.kickoff is not None or self.eps != 0.0:
            raise ParameterError("ResonanceLaw: law = 'resonance', no kick-off and no dead "
                                 "zone (it is open loop)")
        if self.direction not in ("open", "closed"):
            raise ParameterError(f"direction = {self.direction!r}: expected 'open' or 'closed'")

    @property
    def force(self) -> float:
        return self.K

    @classmethod
    def from_params(cls, params: Params, *, force: float | None = None,  # type: ignore[override]
                    ratio: float | None = None, duty: float | None = None,
                    phase: float | None = None, target: Stop | None = None) -> ResonanceLaw:
        """The ``[strategies]`` resonance settings, tuned on this parameter set's
        natural frequency (``ratio`` scales it)."""
        def get(key: str) -> float:
            return params[f"strategies.{key}"]

        ratio = get("resonance_ratio") if ratio is None else float(ratio)
        _finite("strategies.resonance_ratio", ratio, 0.0, 10.0, lo_open=True)
        return cls(K=get("resonance_force") if force is None else float(force),
                   frequency=ratio * natural_frequency(params),
                   duty=get("resonance_duty") if duty is None else float(duty),
                   phase=get("resonance_phase") if phase is None else float(phase),
                   direction=target or params["target.stop"])

    def kernel_slots(self) -> dict[str, float]:
        sign = 1.0 if self.direction == "open" else -1.0
        return {"WAVE_F": sign * self.K, "WAVE_FREQ": self.frequency, "WAVE_DUTY": self.duty,
                "WAVE_PHASE": self.phase}


@dataclass(frozen=True)
class BoundLaw(KeyOnLaw):
    """The current-limit bound: the most energy any law can pump per stroke.

    ``u`` is at the coil bound in the direction of ``v`` (an unbounded
    request, saturated) until the energy reaches ``energy_target`` (J), then
    the energy law holds it there; the release is a kick-off at the bound
    towards the target. Pumping at the bound for ever (the paper's law with
    an unbounded request) does not enter ``Omega``: the armature ends
    hammering both stops.
    """

    K: float = UNBOUNDED
    law: str = "bound"  # type: ignore[assignment]
    energy_target: float = 0.0

    def __post_init__(self) -> None:
        _finite("K", self.K, 0.0, 1e12)
        _finite("energy_target", self.energy_target, 0.0, 1e12, lo_open=True)
        if self.law != "bound":
            raise ParameterError("BoundLaw: law = 'bound'")

    @classmethod
    def from_params(cls, params: Params, *, target: Stop | None = None,  # type: ignore[override]
                    depth: float | None = None) -> BoundLaw:
        """Energy target: rest ``depth`` target radii inside ``Omega`` (default
        ``strategies.bound_depth``); released by a kick-off of ``control.kickoff_time``
        (1 ms if none) at the bound."""
        region = TargetRegion.from_params(params, target)
        depth = params["strategies.bound_depth"] if depth is None else float(depth)
        _finite("strategies.bound_depth", depth, 0.0, 1.0, lo_open=True)
        inward = 1.0 if region.stop == "open" else -1.0
        x_rest = region.x_threshold + inward * depth * region.rx
        e_target = 0.5 * params["plant.k"] * (x_rest - params.x0) ** 2
        duration = params["control.kickoff_time"] or 1e-3
        return cls(energy_target=e_target, kickoff=Kickoff(duration, UNBOUNDED, region.stop))

    def kernel_slots(self) -> dict[str, float]:
        return {"ESTAR": self.energy_target}
