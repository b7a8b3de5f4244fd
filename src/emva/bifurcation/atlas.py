"""The design atlas: every landmark continued in a second parameter.

Each landmark is the threshold gain of a *defining condition* that is false
below it and true above it, at fixed second parameter ``p``:

* ``fold``: some orbit released near the fold's turning point comes back
  further out (``max_x [P(x) - x] > 0`` over a window that follows the fold);
* ``sliding``: orbits released just outside the equilibrium set grow;
* ``hopf``: closed form ``K = Fs`` while the coils can exceed ``Fs`` at ``x0``;
* ``target_entry``: the orbit released at rest on the ellipse's nearest point
  comes back further out;
* ``grazing``: the orbit released at rest on a stop grows (or impacts);
* ``tk_tmax``: the key-on manoeuvre meets the specification (8), i.e.
  ``t_k <= t_max`` (the least such gain);
* ``impact_energy``: the impacts of the uncaught loop exceed the energy limit
  of ``emva tune`` (:class:`emva.tuning.ImpactLimit`).

A curve ``K(p)`` is followed by a predictor-corrector in ``(K, p)``: a secant
predictor in ``p``, a corrector that brackets the sign change of the
condition around the predicted gain (widening from the predicted error) and
bisects it to ``tol``, and a step in ``p`` that grows when the prediction was
good and halves when the corrector fails. A curve that cannot be continued
down to the smallest step ends there: the landmark dies (or is born) at a
codimension-two point, which is reported with the bracket in ``p``. Curves
crossing each other (the fold meeting the sliding point, the target entry
meeting the grazing, ...) are reported as codimension-two points too.

The admissible band is ``[K_low(p), K_high(p)]`` with ``K_low = max(target
entry, t_k = t_max)`` and ``K_high`` the impact-energy limit; the robust gain
is the one admissible over the widest range of ``p`` around the nominal value
(reported as the largest symmetric relative uncertainty it tolerates).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import EmvaInputError
from ..params import Params
from ..runner import Runner, serial
from ..simulate import Plant
from ..target import TargetRegion
from ._numerics import bisect_predicate
from .equilibria import equilibrium_set
from .landmarks import _edge_grows, _grows_from, _max_gain
from .orbits import OrbitOptions, analyse_orbits
from .returnmap import ReturnMap
from .second import SecondParameter

__all__ = ["CURVES", "AtlasOptions", "AtlasResult", "CurvePoint", "LandmarkCurve",
           "design_atlas", "regions_at"]

CURVES = ("fold", "sliding", "hopf", "target_entry", "tk_tmax", "grazing", "impact_energy")

# pairs of curves whose meeting is a codimension-two point, and its name
_MEETINGS = (
    ("fold", "sliding", "fold meets sliding"),
    ("target_entry", "grazing", "target entry meets grazing"),
    ("grazing", "hopf", "grazing meets Hopf"),
    ("sliding", "hopf", "sliding meets Hopf"),
    ("target_entry", "hopf", "target entry meets Hopf"),
    ("tk_tmax", "impact_energy", "band closes (t_k = t_max meets the impact limit)"),
    ("target_entry", "impact_energy", "band closes (target entry meets the impact limit)"),
)


@dataclass(frozen=True)
class AtlasOptions:
    """Range of the second parameter, gain range and curve tolerances.

    ``p_points``: values of ``p`` every continued curve must have a point at
    (to compare with one-parameter analyses there)."""

    p_range: tuple[float, float]
    curves: tuple[str, ...] = CURVES
    kmin: float = 0.0
    kmax: float = 30.0
    tol: float = 1e-4
    steps: int = 12
    min_step: float = 1.0 / 256
    max_widen: float = 4.0
    p_points: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        lo, hi = self.p_range
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise EmvaInputError(f"range [{lo:g}, {hi:g}]: expected two finite values, "
                                 "the lower first")
        bad = [c for c in self.curves if c not in CURVES]
        if bad:
            raise EmvaInputError(f"curves {bad}: expected some of {', '.join(CURVES)}")
        if not 0 <= self.kmin < self.kmax or not self.tol > 0 or self.steps < 2:
            raise EmvaInputError("atlas: expected 0 <= kmin < kmax, tol > 0 and steps >= 2")


@dataclass(frozen=True)
class CurvePoint:
    p: float
    K: float
    bracket: tuple[float, float]

    def to_dict(self) -> dict:
        return {"p": self.p, "K": self.K, "bracket": list(self.bracket)}


@dataclass(frozen=True)
class LandmarkCurve:
    """Points of one landmark in ``p`` order; ``ends`` says why each end stops
    (``range`` or the reason the landmark dies there)."""

    name: str
    points: tuple[CurvePoint, ...]
    ends: tuple[str, str]
    evaluations: int

    def __len__(self) -> int:
        return len(self.points)

    @property
    def p(self) -> np.ndarray:
        return np.array([q.p for q in self.points])

    @property
    def K(self) -> np.ndarray:
        return np.array([q.K for q in self.points])

    def at(self, p: float) -> float | None:
        """``K`` interpolated at ``p``, or ``None`` outside the curve."""
        if not self.points:
            return None
        ps = self.p
        if p < ps[0] - 1e-12 or p > ps[-1] + 1e-12:
            return None
        return float(np.interp(p, ps, self.K))

    def to_list(self) -> list[dict]:
        return [q.to_dict() for q in self.points]


# -- the valve at one value of p ---------------------------------------------------------
class _Valve:
    def __init__(self, params: Params):
        self.params = params
        self.plant = Plant.from_params(params)
        self.maps = (ReturnMap(params, 1, True, plant=self.plant),
                     ReturnMap(params, -1, True, plant=self.plant))
        self.target = TargetRegion.from_params(params)
        self.evaluations = 0


def _condition(name: str, valve: _Valve, K: float, state: dict) -> bool:
    """The landmark's defining condition at gain ``K`` (false below, true above)."""
    valve.evaluations += 1
    p = valve.params
    if name == "fold":
        eq = equilibrium_set(p, K, plant=valve.plant)
        x, w = state["x"], state["w"]
        lo = max(x - w, eq.hi + 1e-9 if eq.stable else p.x0 + 1e-9)
        hi = min(x + w, p["plant.x_max"] - 1e-9)
        if not lo < hi:
            return True
        # a window cut by the set's edge has no outer bound below
        state["window"] = (-np.inf if eq.stable and lo <= eq.hi + 2e-9 else lo, hi)
        best, xb = _max_gain(valve.maps[0], K, lo, hi)
        if best > 0.0:
            state["x_found"] = xb
        return best > 0.0
    if name == "sliding":
        return _edge_grows(valve.maps, K, 1e-10)
    if name == "grazing":
        return any(_grows_from(m, p["plant.x_max"] if m.side > 0 else p["plant.x_min"], K)
                   for m in valve.maps)
    if name == "target_entry":
        rmap = valve.maps[0] if valve.target.stop == "open" else valve.maps[1]
        return _grows_from(rmap, valve.target.x_threshold, K)
    if name == "tk_tmax":
        from ..keyon import keyon

        r = keyon(p, K, catch=False, samples=2, keep_trajectory=False,
                  t_end=1.05 * p["target.t_max"], plant=valve.plant)
        return bool(r.spec_ok)
    if name == "impact_energy":
        from ..tuning import ImpactLimit, attractor_impact_speed

        limit = ImpactLimit()
        return attractor_impact_speed(p, K, limit, valve.plant) > limit.speed_limit(p)
    raise ValueError(name)


def _hopf_K(params: Params) -> float | None:
    plant = Plant.from_params(params)
    lower, upper = plant.force_bounds(params.x0)
    fs = params["friction.Fs"]
    return fs if min(float(upper), -float(lower)) > fs else None


def _bracket(name: str, valve: _Valve, K_pred: float, h: float, opts: AtlasOptions,
             state: dict) -> tuple[float, float] | None:
    """``[lo, hi]`` around ``K_pred`` with the condition false at ``lo`` and true at
    ``hi``, widening from ``h`` up to ``max_widen`` N; ``None`` when none is found."""
    K_pred = min(max(K_pred, opts.kmin), opts.kmax)
    here = _condition(name, valve, K_pred, state)
    step = h
    last = K_pred
    while step <= opts.max_widen:
        K = last - step if here else last + step
        K = min(max(K, opts.kmin), opts.kmax)
        c = _condition(name, valve, K, state)
        if c != here:
            return (K, last) if here else (last, K)
        if K in (opts.kmin, opts.kmax):
            return None
        last = K
        step *= 2.0
    return None


def _fold_alive(valve: _Valve, K: float, state: dict) -> bool:
    """A saddle-node, not the edge of the set nor an orbit that simply grows: the
    peak of ``P - x`` lies off the set's edge and inside its window."""
    eq = equilibrium_set(valve.params, K, plant=valve.plant)
    x = state.get("x_found", state["x"])
    lo, hi = state.get("window", (-np.inf, np.inf))
    margin = 0.02 * (hi - lo) if np.isfinite(lo) else 0.02 * (hi - x)
    inside = lo + margin < x < hi - margin
    if not ((not eq.stable or x > eq.hi + 2e-8) and inside):
        return False
    # a saddle-node has the multiplier 1 (an unstable cycle entering the window has > 1)
    lin = valve.maps[0].linearize(x, K)
    return lin.defined and abs(lin.P_x - 1.0) < 0.2


def _fold_end(valve: _Valve, state: dict) -> str:
    eq = equilibrium_set(valve.params, state.get("K_last", 0.0), plant=valve.plant)
    x = state.get("x_found", state["x"])
    if eq.stable and x <= eq.hi + 1e-6:
        return ("fold meets sliding: the fold reaches the equilibrium set (to within the "
                "curve tolerance)")
    return ("fold ends: no saddle-node of cycles (no peak of P - x with multiplier 1 "
            "next to the last fold)")


def _trace(task: tuple) -> tuple[str, int, list[CurvePoint], str, int]:
    """Follow one landmark from its nominal point in one direction of ``p``."""
    name, params, second, start, direction, opts, state0 = task
    p_lo, p_hi = opts.p_range
    span = p_hi - p_lo
    p_end = p_hi if direction > 0 else p_lo
    dp = span / opts.steps
    dp_min = span * opts.min_step
    state = dict(state0)
    pts: list[CurvePoint] = [start]
    reason = "range"
    evaluations = 0
    while abs(pts[-1].p - p_end) > 1e-12:
        cur = pts[-1]
        p_next = cur.p + direction * dp
        if (p_next - p_end) * direction > 0:
            p_next = p_end
        # land on every requested value of p on the way
        ahead = [q for q in opts.p_points
                 if (q - cur.p) * direction > 1e-12 and (p_next - q) * direction > 1e-12]
        if ahead:
            p_next = min(ahead, key=lambda q: abs(q - cur.p))
        slope = ((pts[-1].K - pts[-2].K) / (pts[-1].p - pts[-2].p)) if len(pts) > 1 else 0.0
        K_pred = cur.K + slope * (p_next - cur.p)
        try:
            valve = _Valve(second.apply(params, p_next))
        except EmvaInputError as exc:
            reason = f"parameter out of range ({exc})"
            break
        h = max(10 * opts.tol, 0.25 * abs(pts[-1].K - pts[-2].K) if len(pts) > 1 else 0.05)
        br = _bracket(name, valve, K_pred, h, opts, state)
        evaluations += valve.evaluations
        ok = br is not None
        if ok:
            b = bisect_predicate(lambda K, v=valve: _condition(name, v, K, state), br[0], br[1],
                                 tol=opts.tol, check_ends=False)
            evaluations += b.evaluations
            if name == "fold" and not _fold_alive(valve, b.hi, state):
                state["K_last"] = b.hi
                ok = False
        if not ok:
            if dp > dp_min:
                dp *= 0.5
                continue
            margin = opts.max_widen / 8
            if K_pred <= opts.kmin + margin or K_pred >= opts.kmax - margin:
                reason = "gain range"
                break
            reason = (f"the landmark ends between p = {cur.p:.6g} and {p_next:.6g}"
                      if name != "fold" else
                      _fold_end(valve, state) + f" between p = {cur.p:.6g} and "
                      f"{p_next:.6g}")
            break
        pts.append(CurvePoint(float(p_next), b.mid, (b.lo, b.hi)))
        if name == "fold":
            x_new = state.get("x_found", state["x"])
            state["w"] = max(3 * abs(x_new - state["x"]), state["w0"])
            state["x"] = x_new
        error = abs(b.mid - K_pred)
        if error < 0.05:
            dp = min(2 * span / opts.steps, 1.5 * dp)
        elif error > 0.5:
            dp = max(dp_min, 0.5 * dp)
    return name, direction, pts[1:], reason, evaluations


@dataclass(frozen=True)
class Codim2Point:
    kind: str
    p: float
    K: float
    p_bracket: tuple[float, float] | None = None

    def to_dict(self) -> dict:
        out = {"kind": self.kind, "p": self.p, "K": self.K}
        if self.p_bracket is not None:
            out["p_bracket"] = list(self.p_bracket)
        return out


@dataclass(frozen=True)
class AtlasResult:
    """Curves, band, robust gain and codimension-two points in one parameter."""

    params: Params
    second: SecondParameter
    options: AtlasOptions
    curves: dict[str, LandmarkCurve]
    absent: dict[str, str]
    band: tuple[dict, ...]
    robust_gain: dict | None
    codim2: tuple[Codim2Point, ...]
    scenario: str
    map: object | None = field(default=None, compare=False)

    def to_dict(self) -> dict:
        out = {
            "param": self.second.name, "nominal": self.second.nominal,
            "range": list(self.options.p_range),
            "curves": {k: c.to_list() for k, c in self.curves.items()},
            "curve_ends": {k: list(c.ends) for k, c in self.curves.items()},
            "absent": self.absent,
            "band": list(self.band),
            "robust_gain": self.robust_gain,
            "codim2": [c.to_dict() for c in self.codim2],
            "scenario_at_nominal": self.scenario,
            "evaluations": {k: c.evaluations for k, c in self.curves.items()},
        }
        if self.map is not None:
            out["map"] = self.map.summary()
        return out

    def with_map(self, atlas_map) -> AtlasResult:
        return AtlasResult(self.params, self.second, self.options, self.curves, self.absent,
                           self.band, self.robust_gain, self.codim2, self.scenario, atlas_map)

    def plot(self, path=None):
        from ..plotting.atlas import plot_atlas

        return plot_atlas(self, path)


# -- band, robust gain, codimension-two points ----------------------------------------------
def _beyond_range(curve: LandmarkCurve, p: float) -> bool:
    """``p`` lies past an end where the curve left the gain range."""
    if not curve.points:
        return False
    return ((p < curve.points[0].p and curve.ends[0] == "gain range")
            or (p > curve.points[-1].p and curve.ends[1] == "gain range"))


def _band(curves: dict[str, LandmarkCurve], ps: np.ndarray, kmax: float) -> list[dict]:
    rows = []
    for p in ps:
        lows = [curves[n].at(p) for n in ("target_entry", "tk_tmax") if n in curves]
        high = curves["impact_energy"].at(p) if "impact_energy" in curves else None
        if high is None and "impact_energy" in curves and _beyond_range(curves["impact_energy"],
                                                                         p):
            high = kmax  # the impact limit lies above the gain range there
        if any(v is None for v in lows) or not lows or high is None:
            rows.append({"p": float(p), "k_low": None, "k_high": None})
            continue
        lo = max(lows)
        rows.append({"p": float(p), "k_low": lo, "k_high": high if high >= lo else None})
    for r, p in zip(rows, ps, strict=True):
        if r["k_low"] is None:
            lows = [curves[n].at(p) for n in ("target_entry", "tk_tmax") if n in curves]
            if lows and all(v is not None for v in lows):
                r["k_low"] = max(lows)
    return rows


def _robust_gain(band: list[dict], nominal: float, relative: bool) -> dict | None:
    """The gain admissible over the widest symmetric range of ``p`` about nominal."""
    ok = [r for r in band if r["k_low"] is not None and r["k_high"] is not None]
    if not ok:
        return None
    ps = np.array([r["p"] for r in band])
    lo = np.array([r["k_low"] if r["k_high"] is not None and r["k_low"] is not None
                   else np.inf for r in band])
    hi = np.array([r["k_high"] if r["k_high"] is not None else -np.inf for r in band])
    if not (ps[0] <= nominal <= ps[-1]):
        return None
    i0 = int(np.argmin(np.abs(ps - nominal)))
    best = None
    for K in np.linspace(min(r["k_low"] for r in ok), max(r["k_high"] for r in ok), 801):
        good = (lo <= K) & (K <= hi)
        if not good[i0]:
            continue
        a = i0
        while a > 0 and good[a - 1]:
            a -= 1
        b = i0
        while b < ps.size - 1 and good[b + 1]:
            b += 1
        half = min(nominal - ps[a], ps[b] - nominal)
        key = (half, ps[b] - ps[a])
        if best is None or key > best[0]:
            best = (key, float(K), (float(ps[a]), float(ps[b])))
    if best is None:
        return None
    (half, _width), K, rng = best
    out = {"K": K, "p_range": list(rng), "symmetric_half_width": half,
           "limited_by_range": bool(rng[0] <= ps[0] or rng[1] >= ps[-1]),
           "method": "largest symmetric range of p about nominal inside [k_low, k_high] "
                     "(curves interpolated linearly on 801 values of p)"}
    if relative and nominal:
        out["tolerated_uncertainty"] = half / nominal
    return out


def _gain_range(band: list[dict], K: float, nominal: float) -> dict:
    """Where one gain ``K`` stays admissible (``admissible``) and meets the
    specification alone (``spec``: above ``k_low``), as ranges of ``p`` about nominal."""
    def contiguous(flags: list[bool], ps: list[float]) -> list[float] | None:
        i0 = int(np.argmin(np.abs(np.array(ps) - nominal)))
        if not flags[i0]:
            return None
        a = b = i0
        while a > 0 and flags[a - 1]:
            a -= 1
        while b < len(ps) - 1 and flags[b + 1]:
            b += 1
        return [ps[a], ps[b]]

    ps = [r["p"] for r in band]
    adm = [r["k_low"] is not None and r["k_high"] is not None and r["k_low"] <= K <= r["k_high"]
           for r in band]
    spec = [r["k_low"] is not None and r["k_low"] <= K for r in band]
    return {"K": K, "admissible": contiguous(adm, ps), "spec": contiguous(spec, ps)}


def _meetings(curves: dict[str, LandmarkCurve]) -> list[Codim2Point]:
    out = []
    for a, b, kind in _MEETINGS:
        if a not in curves or b not in curves:
            continue
        ca, cb = curves[a], curves[b]
        ps = sorted(set(ca.p.tolist()) | set(cb.p.tolist()))
        prev = None
        for p in ps:
            ka, kb = ca.at(p), cb.at(p)
            if ka is None or kb is None:
                prev = None
                continue
            d = ka - kb
            if prev is not None and prev[1] * d < 0:
                s = prev[1] / (prev[1] - d)
                pm = prev[0] + s * (p - prev[0])
                out.append(Codim2Point(kind, pm, float(ca.at(pm)), (prev[0], p)))
            prev = (p, d)
    return out


def regions_at(result: AtlasResult, p: float, K: float) -> str | None:
    """The region the curves give at ``(p, K)``: the stable cycle is born at the
    fold, else at the sliding point (born on the set's edge), else at the Hopf
    point (born from ``x0``, as without a Stribeck dip); it dies at the grazing;
    the set collapses at the Hopf curve. A valve without any stable cycle (no
    viscous damping) is beyond what the curves alone can tell."""
    from .scenario import region_name

    c = result.curves
    hopf = c["hopf"].at(p) if "hopf" in c else None
    graze = c["grazing"].at(p) if "grazing" in c else None
    birth = c["fold"].at(p) if "fold" in c else None
    if birth is None and "sliding" in c:
        birth = c["sliding"].at(p)
    if birth is None:
        birth = hopf
    rest = hopf is None or K < hopf
    impact = graze is not None and K >= graze
    cycle = birth is not None and K >= birth and not impact
    return region_name(rest, cycle, impact)


# -- the driver -------------------------------------------------------------------------------
def _nominal_points(params: Params, opts: AtlasOptions, tol: float
                    ) -> tuple[dict[str, CurvePoint], dict[str, dict], dict[str, str], str]:
    """Every landmark at the nominal parameter set (the curves' seeds)."""
    orb = analyse_orbits(params, OrbitOptions(kmin=opts.kmin, kmax=opts.kmax, tol=tol,
                                              separatrix_points=8, describing_points=2,
                                              equilibrium_checks=1))
    seeds: dict[str, CurvePoint] = {}
    states: dict[str, dict] = {}
    absent: dict[str, str] = {}
    for name in ("fold", "sliding", "hopf", "target_entry", "grazing"):
        lm = orb.landmarks[name]
        if lm.K is None:
            absent[name] = lm.method
            continue
        seeds[name] = CurvePoint(0.0, float(lm.K), tuple(lm.interval))
        states[name] = {}
    if "fold" in seeds:
        x = orb.landmarks["fold"].x
        states["fold"] = {"x": x, "w": 2e-5, "w0": 2e-5}
    valve = _Valve(params)
    for name in ("tk_tmax", "impact_energy"):
        grid = np.arange(opts.kmin, opts.kmax + 1e-9, 0.5)
        flags = [_condition(name, valve, float(K), {}) for K in grid]
        j = next((i for i in range(1, grid.size) if flags[i] and not flags[i - 1]), None)
        if j is None:
            absent[name] = ("no gain in the range where the condition switches on "
                            f"(scanned [{opts.kmin:g}, {opts.kmax:g}] N in 0.5 N steps)")
            continue
        b = bisect_predicate(lambda K, n=name: _condition(n, valve, K, {}), float(grid[j - 1]),
                             float(grid[j]), tol=tol, check_ends=False)
        seeds[name] = CurvePoint(0.0, b.mid, (b.lo, b.hi))
        states[name] = {}
    return seeds, states, absent, orb.scenario.summary() if orb.scenario else ""


def design_atlas(params: Params, param: str, options: AtlasOptions, *,
                 runner: Runner | None = None) -> AtlasResult:
    """Continue each landmark in the second parameter ``param`` over ``options.p_range``."""
    second = SecondParameter.of(param, params)
    p_lo, p_hi = options.p_range
    for end in (p_lo, p_hi):
        second.apply(params, end)  # a range outside the key's bounds fails here, in one line
    p0 = min(max(second.nominal, p_lo), p_hi)
    base = second.apply(params, p0)
    seeds, states, absent, scenario = _nominal_points(base, options, options.tol)
    absent = {k: v for k, v in absent.items() if k in options.curves}
    curves: dict[str, LandmarkCurve] = {}
    hopf_pts: list[CurvePoint] = []
    hopf_born: list[Codim2Point] = []
    if "hopf" in options.curves:
        # closed form along p; where the coils cannot beat Fs at x0 it dies
        grid = np.linspace(p_lo, p_hi, 4 * options.steps + 1)
        alive = []
        for p in grid:
            K = _hopf_K(second.apply(params, float(p)))
            alive.append(K is not None)
            if K is not None:
                hopf_pts.append(CurvePoint(float(p), K, (K, K)))
        for a, b, ya, yb in zip(grid, grid[1:], alive, alive[1:], strict=False):
            if ya != yb:
                br = bisect_predicate(
                    lambda q, y=yb: (_hopf_K(second.apply(params, q)) is not None) == y,
                    float(a), float(b), tol=1e-6 * (p_hi - p_lo), check_ends=False)
                q = br.lo if ya else br.hi
                hopf_born.append(Codim2Point(
                    "Hopf point " + ("dies" if ya else "is born")
                    + ": the coils' bound at x0 meets Fs", br.mid,
                    float(second.apply(params, q)["friction.Fs"]), (br.lo, br.hi)))
        if hopf_pts:
            curves["hopf"] = LandmarkCurve("hopf", tuple(hopf_pts), ("range", "range"), 0)
            absent.pop("hopf", None)
    tasks = []
    for name in options.curves:
        if name == "hopf" or name not in seeds:
            continue
        start = CurvePoint(p0, seeds[name].K, seeds[name].bracket)
        for direction in (-1, 1):
            if (direction < 0 and p0 > p_lo) or (direction > 0 and p0 < p_hi):
                tasks.append((name, params, second, start, direction, options, states[name]))
    traced = serial(runner).map(_trace, tasks, stage="atlas curves")
    for name in options.curves:
        if name == "hopf" or name not in seeds:
            continue
        down = next((t for t in traced if t[0] == name and t[1] < 0), None)
        up = next((t for t in traced if t[0] == name and t[1] > 0), None)
        start = CurvePoint(p0, seeds[name].K, seeds[name].bracket)
        pts = (list(reversed(down[2])) if down else []) + [start] + (up[2] if up else [])
        ends = (down[3] if down else "range", up[3] if up else "range")
        ev = (down[4] if down else 0) + (up[4] if up else 0)
        curves[name] = LandmarkCurve(name, tuple(pts), ends, ev)
    codim2 = _meetings(curves) + hopf_born
    for c in curves.values():
        for k, end in enumerate(c.ends):
            if end not in ("range", "gain range") and c.points:
                q = c.points[0] if k == 0 else c.points[-1]
                kind = end.split(":")[0] if ":" in end else f"{c.name} ends"
                codim2.append(Codim2Point(kind, q.p, q.K))
    ps = sorted({q.p for c in curves.values() for q in c.points}
                | set(np.linspace(p_lo, p_hi, 2 * options.steps + 1).tolist()))
    band = _band(curves, np.array(ps), options.kmax)
    # the robust gain reads the curves on a fine grid in p (linear between points)
    fine = _band(curves, np.union1d(np.linspace(p_lo, p_hi, 801), [p0]), options.kmax)
    robust = _robust_gain(fine, p0, relative=True)
    if robust is not None:
        robust["design_gain"] = _gain_range(fine, params["control.K"], p0)
    return AtlasResult(params, second, options, curves, absent, tuple(band), robust,
                       tuple(sorted(codim2, key=lambda c: c.p)), scenario)
