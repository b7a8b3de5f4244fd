"""Target regions Omega_o and Omega_c of eq. (7)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .errors import ParameterError

__all__ = ["TargetRegion"]


@dataclass(frozen=True)
class TargetRegion:
    """The ellipse ``((x - xc)/rx)^2 + (v/rv)^2 <= 1`` near one stop."""

    xc: float
    rx: float
    rv: float
    stop: Literal["open", "closed"] = "open"

    def __post_init__(self) -> None:
        for name in ("xc", "rx", "rv"):
            value = getattr(self, name)
            if not math.isfinite(value) or (name != "xc" and value <= 0):
                raise ParameterError(f"target.{name} = {value:g}: expected a finite number > 0")

    @classmethod
    def from_params(cls, params, stop: str | None = None) -> TargetRegion:
        stop = stop or params["target.stop"]
        if stop not in ("open", "closed"):
            raise ParameterError(f"target.stop = {stop!r}: expected 'open' or 'closed'")
        xc = params["target.x_open"] if stop == "open" else params["target.x_closed"]
        return cls(xc, params["target.rx"], params["target.rv"], stop)

    def contains(self, x, v) -> np.ndarray:
        return self.level(x, v) <= 1.0

    def level(self, x, v) -> np.ndarray:
        """``((x - xc)/rx)^2 + (v/rv)^2``: below 1 inside."""
        x = np.asarray(x, dtype=float)
        v = np.asarray(v, dtype=float)
        return ((x - self.xc) / self.rx) ** 2 + (v / self.rv) ** 2

    @property
    def x_threshold(self) -> float:
        """Position closest to the rest position on the ellipse (v = 0)."""
        return self.xc - self.rx if self.stop == "open" else self.xc + self.rx

    def outline(self, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
        th = np.linspace(0, 2 * np.pi, n)
        return self.xc + self.rx * np.cos(th), self.rv * np.sin(th)
