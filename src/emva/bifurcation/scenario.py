"""Which scenario a valve follows along the gain, and the regions it implies.

The paper's valve goes through regions I-IV in that order (a cycle born at a
fold, the equilibrium set collapsing at the Hopf point, the cycle grazing a
stop), but other valid valves do not: without a Stribeck dip (``Fc = Fs``)
the cycle grows out of ``x0`` at the Hopf point; with a very thin Stribeck
layer it is born on the edge of the equilibrium set, without a fold; without
viscous damping there is no stable cycle at all and the orbits from the
stops grow until they impact; at a low current limit the set never
collapses. The scenario is therefore read, not assumed:

* :func:`read_branch` says how the stable part of the continued branch of
  cycles begins and ends (at a fold, on the edge of the equilibrium set, at
  ``x0``, at a stop, at the end of the gain range);
* :func:`regions_from` splits the gain range where any of three facts
  changes -- the equilibrium set is stable (below the Hopf point), a stable
  non-impacting cycle exists (between its birth and its death), orbits from a
  stop keep impacting (above the grazing) -- and names each piece by the
  attractors that coexist on it (the paper's I-IV where they match).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .continuation import CycleBranch
from .landmarks import Landmark, Region

__all__ = ["BranchReading", "Scenario", "read_branch", "region_name", "regions_from"]

# how a branch end is named in a scenario
_END_WORDS = {"equilibrium set": "edge", "stop": "stop", "x0": "x0", "k range": "range"}

#: (equilibrium set stable, stable cycle, impacting motion) -> name, description
REGION_NAMES: dict[tuple[bool, bool, bool], tuple[str, str]] = {
    (True, False, False): ("I", "only the equilibrium set is stable"),
    (True, True, False): ("II", "stable equilibrium set, unstable cycle (or the set's edge), "
                                "stable cycle"),
    (False, True, False): ("III", "unstable equilibrium and a stable cycle growing with K"),
    (False, False, True): ("IV", "multi-impacting motion and the unstable equilibrium"),
    (True, False, True): ("I+IV", "stable equilibrium set beside a multi-impacting motion "
                                  "(no stable cycle)"),
    (True, True, True): ("II+IV", "stable equilibrium set, stable cycle and a "
                                  "multi-impacting motion"),
    (False, True, True): ("III+IV", "stable cycle beside a multi-impacting motion"),
    (False, False, False): ("none", "no attractor found (neither rest, cycle nor impacts)"),
}


def region_name(rest: bool, cycle: bool, impacting: bool) -> str:
    """The region's name for a combination of attractors (see :data:`REGION_NAMES`)."""
    return REGION_NAMES[(bool(rest), bool(cycle), bool(impacting))][0]


@dataclass(frozen=True)
class BranchReading:
    """How the stable part of a continued branch begins and ends in ``K``.

    ``birth``/``death``: ``fold`` (the stable cycle turns into an unstable one),
    ``edge`` (it runs into the equilibrium set), ``x0`` (its amplitude
    vanishes), ``stop`` (it touches a stop), ``range`` (the gain range ends),
    ``stability`` (its multiplier leaves the unit circle otherwise),
    ``unresolved`` (the continuation stopped for a numerical reason), or
    ``none`` when there is no stable part. ``birth_K``/``death_K`` are the
    gains of the last points on the branch there; ``beyond_fold`` is how the
    unstable part past a fold at the birth ends (``edge`` for the paper's
    sliding bifurcation).
    """

    birth: str
    birth_K: float | None
    death: str
    death_K: float | None
    beyond_fold: str | None = None
    birth_bracket: tuple[float, float] | None = None
    death_bracket: tuple[float, float] | None = None

    @property
    def stable_cycle(self) -> bool:
        return self.birth != "none"

    def to_dict(self) -> dict:
        return {"birth": self.birth, "birth_K": self.birth_K, "death": self.death,
                "death_K": self.death_K, "beyond_fold": self.beyond_fold}

    @classmethod
    def absent(cls) -> BranchReading:
        return cls("none", None, "none", None)


def _end_word(reason: str) -> str:
    return _END_WORDS.get(reason, "unresolved")


def read_branch(branch: CycleBranch | None) -> BranchReading:
    """Read the stable segment of ``branch`` that holds its start cycle."""
    if branch is None or len(branch) == 0:
        return BranchReading.absent()
    segs = branch.segments()
    st = branch.stable
    seg = next((s for s in segs if s[0] <= branch.start < s[1]), None)
    if seg is None or not st[branch.start]:
        stable_segs = [s for s in segs if st[s[0]]]
        if not stable_segs:
            return BranchReading.absent()
        seg = max(stable_segs, key=lambda s: s[1] - s[0])
    i, j = seg[0], seg[1] - 1
    ends = []
    for idx, outward, branch_end in ((i, i - 1, 0), (j, j + 1, 1)):
        if 0 <= outward < len(branch):
            a, b = sorted((idx, outward))
            word = "fold" if a in branch.folds else "stability"
            bracket = (float(min(branch.K[a], branch.K[b])), float(max(branch.K[a],
                                                                       branch.K[b])))
        else:
            word = _end_word(branch.ends[branch_end].reason)
            bracket = None
        ends.append((float(branch.K[idx]), word, bracket, branch_end))
    (k1, w1, b1, e1), (k2, w2, b2, e2) = sorted(ends, key=lambda e: e[0])
    beyond = None
    if w1 == "fold":
        # the unstable part continues from the fold to the branch end on that side
        beyond = _end_word(branch.ends[e1].reason)
    return BranchReading(w1, k1, w2, k2, beyond, b1, b2)


@dataclass(frozen=True)
class Scenario:
    """What happens along ``K``: how the stable cycle is born and dies, whether
    the equilibrium set collapses, and the landmarks that bound each region."""

    branch: BranchReading
    birth_landmark: str | None
    death_landmark: str | None
    collapse: str | None
    impacts: str | None

    def summary(self) -> str:
        b = self.branch
        words = {"fold": "at a fold", "edge": "on the edge of the equilibrium set",
                 "x0": "from x0 at the Hopf point", "range": "before the gain range",
                 "stop": "at a stop", "stability": "where its multiplier crosses 1",
                 "unresolved": "where the continuation stopped"}
        if not b.stable_cycle:
            parts = ["no stable cycle"]
        else:
            parts = [f"stable cycle born {words.get(b.birth, b.birth)}"]
            if b.birth == "fold" and b.beyond_fold == "edge":
                parts.append("its unstable twin slides into the equilibrium set")
            if b.death == "stop":
                parts.append("it grazes a stop")
            elif b.death == "edge":
                parts.append("it vanishes on the equilibrium set")
            elif b.death == "range":
                parts.append("it persists to the end of the gain range")
            else:
                parts.append(f"it ends {words.get(b.death, b.death)}")
        parts.append("the equilibrium set collapses at the Hopf point" if self.collapse
                     else "the equilibrium set never collapses")
        if self.impacts and not (b.stable_cycle and b.death == "stop"):
            parts.append("orbits from a stop impact above the grazing gain")
        return "; ".join(parts)

    def to_dict(self) -> dict:
        return {**self.branch.to_dict(), "birth_landmark": self.birth_landmark,
                "death_landmark": self.death_landmark, "summary": self.summary()}


def _known(lm: Landmark | None) -> float | None:
    return None if lm is None or lm.K is None else float(lm.K)


def regions_from(landmarks: dict[str, Landmark], scenario: Scenario, kmin: float,
                 kmax: float) -> tuple[Region, ...]:
    """Regions between the landmarks that change the set of attractors.

    Each boundary is a located landmark (the named birth and death of the
    stable cycle, the Hopf point, the grazing); between two boundaries the
    attractors are constant and give the name (:data:`REGION_NAMES`).
    """
    hopf = _known(landmarks.get(scenario.collapse)) if scenario.collapse else None
    graze = _known(landmarks.get(scenario.impacts)) if scenario.impacts else None
    birth = (_known(landmarks.get(scenario.birth_landmark)) if scenario.birth_landmark
             else None)
    death = (_known(landmarks.get(scenario.death_landmark)) if scenario.death_landmark
             else None)
    has_cycle = scenario.branch.stable_cycle
    if has_cycle and birth is None:
        birth = kmin if scenario.branch.birth == "range" else scenario.branch.birth_K
    if has_cycle and death is None:
        death = math.inf if scenario.branch.death == "range" else scenario.branch.death_K

    def state(K: float) -> tuple[bool, bool, bool]:
        rest = hopf is None or K < hopf
        cycle = has_cycle and birth is not None and death is not None and birth <= K < death
        impact = graze is not None and K >= graze
        return rest, cycle, impact

    cuts: dict[float, str] = {}
    for name, K in ((scenario.birth_landmark or "cycle_birth", birth),
                    (scenario.death_landmark or "cycle_death", death),
                    (scenario.collapse, hopf), (scenario.impacts, graze)):
        if K is not None and kmin < K < kmax and name:
            cuts.setdefault(float(K), name)
    points = [kmin, *sorted(cuts), kmax]
    out: list[Region] = []
    for lo, hi in zip(points, points[1:], strict=False):
        if hi <= lo:
            continue
        s = state(0.5 * (lo + hi))
        name, text = REGION_NAMES[s]
        if out and out[-1].name == name:
            prev = out[-1]
            out[-1] = Region(name, (prev.interval[0], hi), prev.lower, cuts.get(hi), text)
            continue
        out.append(Region(name, (lo, hi), cuts.get(lo), cuts.get(hi), text))
    return tuple(out)
