"""What every simulator returns besides its samples: the event log and a state sample."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._layout import EVENT_NAMES

__all__ = ["EventLog", "StateSample"]


@dataclass(frozen=True)
class EventLog:
    """Every event of a run, in time order: ``t``, ``kind``, ``x``, ``v``.

    For impacts ``v`` is the incoming velocity; for the other kinds the
    state just after the event. The kinds are those of every simulator
    (``catch_start`` only occurs on the virtual bench).
    """

    t: np.ndarray
    code: np.ndarray
    x: np.ndarray
    v: np.ndarray

    @classmethod
    def from_buffers(cls, n: int, t: np.ndarray, code: np.ndarray, x: np.ndarray,
                     v: np.ndarray) -> EventLog:
        """The first ``n`` entries of a kernel's event buffers (copied)."""
        return cls(t[:n].copy(), code[:n].copy(), x[:n].copy(), v[:n].copy())

    @property
    def kind(self) -> list[str]:
        return [EVENT_NAMES[c] for c in self.code]

    def __len__(self) -> int:
        return int(self.t.size)

    def of_kind(self, *kinds: str) -> EventLog:
        codes = [EVENT_NAMES.index(k) for k in kinds]
        m = np.isin(self.code, codes)
        return type(self)(self.t[m], self.code[m], self.x[m], self.v[m])

    def records(self) -> list[dict]:
        return [{"t": float(t), "kind": EVENT_NAMES[c], "x": float(x), "v": float(v)}
                for t, c, x, v in zip(self.t, self.code, self.x, self.v, strict=True)]


@dataclass(frozen=True)
class StateSample:
    """The state ``(t, x, v)`` at one instant (a target entry, a detection, a seat)."""

    t: float
    x: float
    v: float

    @classmethod
    def or_none(cls, t: float, x: float, v: float) -> StateSample | None:
        """``None`` where the kernel left NaN (the instant never came)."""
        return None if np.isnan(t) else cls(float(t), float(x), float(v))

    def to_dict(self) -> dict:
        return {"t": self.t, "x": self.x, "v": self.v}
