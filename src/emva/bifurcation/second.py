"""The second parameter of a design atlas: what varies beside the gain.

``friction.scale`` multiplies ``Fc``, ``Fs`` and ``b`` together (nominal 1:
wear or temperature changes all friction forces alike); ``magnet.Imax``
keeps the catch current within the limit; any other numeric key of
:data:`emva.params.SCHEMA` (``friction.Fc``, ``friction.b``, ``plant.m``,
``plant.k``, ``impact.r``, ...) takes the value itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import EmvaInputError
from ..params import SCHEMA, Params
from ._model import with_imax

__all__ = ["FRICTION_SCALE", "SecondParameter"]

FRICTION_SCALE = "friction.scale"
_SCALED = ("friction.Fc", "friction.Fs", "friction.b")


@dataclass(frozen=True)
class SecondParameter:
    """``name`` and its ``nominal`` value in the base parameter set."""

    name: str
    nominal: float
    unit: str

    @classmethod
    def of(cls, name: str, params: Params) -> SecondParameter:
        if name == FRICTION_SCALE:
            return cls(name, 1.0, "")
        section, _, key = name.partition(".")
        spec = next((k for k in SCHEMA.get(section, ()) if k.name == key), None)
        if spec is None or spec.kind is not float:
            numeric = [f"{s}.{k.name}" for s, keys in SCHEMA.items() if not s.startswith("_")
                       for k in keys if k.kind is float]
            raise EmvaInputError(f"second parameter {name!r}: expected {FRICTION_SCALE} or a "
                                 f"numeric key such as {', '.join(numeric[:8])}, ...")
        return cls(name, float(params[name]), spec.unit)

    def apply(self, params: Params, value: float) -> Params:
        """The parameter set at ``value`` (validated: out-of-range values raise)."""
        value = float(value)
        if not math.isfinite(value):
            raise EmvaInputError(f"{self.name} = {value!r}: expected a finite number")
        if self.name == FRICTION_SCALE:
            if value < 0:
                raise EmvaInputError(f"{self.name} = {value:g}: expected a scale >= 0")
            return params.replace({k: params[k] * value for k in _SCALED})
        if self.name == "magnet.Imax":
            return with_imax(params, value)
        return params.replace({self.name: value})

    def label(self) -> str:
        if self.name == FRICTION_SCALE:
            return "friction scale (Fc, Fs, b)"
        return f"{self.name} ({self.unit})" if self.unit else self.name
