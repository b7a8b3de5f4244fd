"""The whole closed-loop bifurcation study (Fig. 7 and Table III).

:func:`bifurcation_analysis` runs, for each current limit, the brute-force
sweeps (one task per direction) and the return-map analysis (one task),
all through one runner, so that on two cores the sweeps of one ``Imax`` run
beside the orbits of another. Results are per current limit
(:class:`BifurcationDiagram`) and together (:class:`BifurcationStudy`).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import EmvaInputError
from ..params import Params
from ..runner import Runner, serial
from ..store import Chunk, ChunkStore
from ..target import TargetRegion
from .landmarks import Landmark, Region
from .orbits import OrbitAnalysis, OrbitOptions, analyse_orbits
from .sweep import DIRECTIONS, ChainResult, SweepOptions, run_chain
from .table import COLUMNS, PoincareTable

__all__ = ["BifurcationDiagram", "BifurcationStudy", "bifurcation_analysis",
           "sweep_estimates"]


@dataclass(frozen=True)
class BifurcationDiagram:
    """Sweeps and orbits at one current limit ``imax`` (A)."""

    orbits: OrbitAnalysis
    chains: tuple[ChainResult, ...]
    sweep_options: SweepOptions | None

    @property
    def imax(self) -> float:
        return self.orbits.imax

    @property
    def params(self) -> Params:
        return self.orbits.params

    @property
    def landmarks(self) -> dict[str, Landmark]:
        return self.orbits.landmarks

    @property
    def regions(self) -> tuple[Region, ...]:
        return self.orbits.regions

    @property
    def table(self) -> PoincareTable:
        return PoincareTable.concat(c.table for c in self.chains)

    def chain(self, direction: str) -> ChainResult | None:
        return next((c for c in self.chains if c.direction == direction), None)

    def to_dict(self) -> dict:
        out = self.orbits.to_dict()
        if self.sweep_options is not None and self.chains:
            o = self.sweep_options
            out["sweep"] = {
                "kmin": o.kmin, "kmax": o.kmax, "dk": o.dk, "transient": o.transient,
                "samples": o.samples, "perturbation": o.perturbation,
                "runs": sum(c.runs for c in self.chains),
                "points": len(self.table),
                "directions": {c.direction: {"statuses": c.statuses,
                                             "perturbed_at": list(c.perturbed),
                                             "wall_time": c.wall_time} for c in self.chains},
                "estimates": sweep_estimates(self),
            }
        return out

    def plot(self, path=None):
        from ..plotting.bifurcation import plot_bifurcation_diagram

        return plot_bifurcation_diagram(self, path)


def _classify(table: PoincareTable, direction: str, x0: float) -> dict[float, str]:
    """``rest``, ``cycle`` or ``impacting`` for each gain of one chain."""
    sel = table.select(direction=direction)
    out: dict[float, str] = {}
    for K in np.unique(sel.K):
        kinds = set(sel.kind[sel.K == K])
        out[float(K)] = ("impacting" if "impact" in kinds else
                         "rest" if kinds == {"rest"} else "cycle")
    return out


def _first(classes: dict[float, str], want: str, after: str | None = None
           ) -> tuple[float, float] | None:
    """Bracket ``[previous K, K]`` where the class first becomes ``want`` (gains rising)."""
    gains = sorted(classes)
    for a, b in zip(gains, gains[1:], strict=False):
        if classes[b] == want and classes[a] != want and (after is None or classes[a] == after):
            return (a, b)
    return None


def sweep_estimates(diagram: BifurcationDiagram) -> dict:
    """Brackets the brute force alone gives (grid resolution, transient bias).

    ``hopf``: the forward sweep leaves rest; ``fold``: the backward sweep's last
    cycle (its ghost can outlive the fold: see the return-map fold);
    ``grazing``: first impacting gain; ``target_entry``: first gain whose points
    reach the ellipse's nearest point.
    """
    table = diagram.table
    x0 = diagram.params.x0
    out: dict[str, dict] = {}
    fwd = _classify(table, "forward", x0) if diagram.chain("forward") else {}
    bwd = _classify(table, "backward", x0) if diagram.chain("backward") else {}
    if fwd:
        br = _first(fwd, "cycle", after="rest")
        if br:
            out["hopf"] = {"interval": list(br), "method": "forward sweep leaves rest"}
    if bwd:
        br = _first(bwd, "cycle", after="rest")
        if br:
            out["fold"] = {"interval": list(br),
                           "method": "backward sweep: last rest / first cycle (a slow ghost "
                                     "near the fold biases this low)"}
    both = {**fwd, **bwd}
    merged = {K: ("impacting" if "impacting" in (fwd.get(K), bwd.get(K)) else c)
              for K, c in both.items()}
    br = _first(merged, "impacting")
    if br:
        out["grazing"] = {"interval": list(br), "method": "first gain with impacts"}
    target = TargetRegion.from_params(diagram.params)
    thr = target.x_threshold
    reach = {}
    for K in np.unique(table.K):
        xs = table.x[(table.K == K) & (table.kind == "turn")]
        reach[float(K)] = ("in" if xs.size and (np.max(xs) >= thr if target.stop == "open"
                                                else np.min(xs) <= thr) else "out")
    br = _first(reach, "in")
    if br:
        out["target_entry"] = {"interval": list(br),
                               "method": "first gain whose turning points reach the threshold"}
    return out


@dataclass(frozen=True)
class BifurcationStudy:
    """Diagrams for one or more current limits (Table III when several)."""

    diagrams: tuple[BifurcationDiagram, ...]

    @property
    def table(self) -> PoincareTable:
        return PoincareTable.concat(d.table for d in self.diagrams)

    def diagram(self, imax: float) -> BifurcationDiagram:
        for d in self.diagrams:
            if math.isclose(d.imax, imax):
                return d
        raise KeyError(imax)

    def to_dict(self) -> list[dict]:
        return [d.to_dict() for d in self.diagrams]

    def table_iii(self) -> list[dict]:
        """One row per current limit: the region boundaries and the target entry."""
        rows = []
        for d in self.diagrams:
            lm = d.landmarks
            row: dict = {"imax": d.imax}
            for key in ("fold", "hopf", "grazing", "target_entry"):
                row[key] = lm[key].K
                row[f"{key}_lo"] = lm[key].interval[0] if lm[key].interval else None
                row[f"{key}_hi"] = lm[key].interval[1] if lm[key].interval else None
            for r in d.regions:
                row[f"region_{r.name}"] = f"[{r.interval[0]:.4f}, {r.interval[1]:.4f})"
            rows.append(row)
        return rows

    def write_table_iii(self, path: str | Path) -> None:
        rows = self.table_iii()
        keys = list(dict.fromkeys(k for r in rows for k in r))
        with Path(path).open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)

    def write(self, path: str | Path) -> Path:
        """The Poincaré points of every sweep, CSV or Parquet by suffix."""
        return self.table.write(path)

    def plot(self, path=None):
        from ..plotting.bifurcation import plot_study

        return plot_study(self, path)


def _chain_chunk(chain: ChainResult) -> Chunk:
    t = chain.table
    return Chunk({c: getattr(t, c) for c in COLUMNS},
                 {"statuses": chain.statuses, "runs": chain.runs,
                  "perturbed": list(chain.perturbed), "wall_time": chain.wall_time})


def _chain_from(chunk: Chunk, direction: str, imax: float) -> ChainResult:
    table = PoincareTable(**{c: (np.asarray(chunk.columns[c], dtype=object) if c in
                                 ("direction", "kind") else
                                 np.asarray(chunk.columns[c], dtype=float)) for c in COLUMNS})
    m = chunk.meta
    return ChainResult(float(imax), direction, table, dict(m["statuses"]), int(m["runs"]),
                       tuple(m["perturbed"]), float(m["wall_time"]))


def _task(task: tuple):
    what, params, options, arg = task
    if what == "orbits":
        return analyse_orbits(params, options, imax=arg)
    return run_chain(params, what, options, imax=arg)


def bifurcation_analysis(params: Params, *, imax: list[float] | None = None,
                         directions: tuple[str, ...] = DIRECTIONS,
                         sweep: SweepOptions | None = None,
                         orbits: OrbitOptions | None = None,
                         runner: Runner | None = None,
                         store: str | Path | None = None) -> BifurcationStudy:
    """Sweeps (``sweep=None`` skips them) and orbits for each current limit.

    All are tasks of ``runner`` (default: here), one stage whose parts are
    ``sweeps`` and ``return map/landmarks``. With ``store`` (a
    ``.parquet`` path) each finished sweep is kept as it completes and the
    file ends as the Poincaré table; a rerun with the same inputs (parameter
    set, current limits, directions, sweep options) loads the finished
    sweeps instead of running them again.

    The landmarks are properties of the loop, not of the sweep's grid: unless
    ``orbits`` is given they are located on ``[0, max(30 N, sweep.kmax)]``.
    """
    imaxes = [params["magnet.Imax"]] if not imax else [float(i) for i in imax]
    if any(not (math.isfinite(i) and i > 0) for i in imaxes):
        raise EmvaInputError(f"--imax {imaxes}: expected currents > 0 A")
    if orbits is None:
        orbits = OrbitOptions(kmax=max(30.0, sweep.kmax if sweep is not None else 30.0))
    tasks: list[tuple] = []
    for i in imaxes:
        tasks.append(("orbits", params, orbits, i))
        if sweep is not None:
            for d in directions:
                sweep.gains(d)
                tasks.append((d, params, sweep, i))
    kept = None
    done: dict[str, Chunk] = {}
    names = [f"{t[0]}-{t[3]:g}A" for t in tasks]
    if store is not None and sweep is not None:
        from .. import __version__

        kept = ChunkStore(store, {"kind": "bifurcation_sweeps", "version": __version__,
                                  "params": params.digest(),
                                  "imax": imaxes, "directions": list(directions),
                                  "sweep": dataclasses.asdict(sweep)})
        done = kept.load()
    results: list = [None] * len(tasks)
    for j, (t, n) in enumerate(zip(tasks, names, strict=True)):
        if n in done:
            results[j] = _chain_from(done[n], t[0], t[3])
    todo = [j for j, r in enumerate(results) if r is None]
    parts = ["return map/landmarks" if tasks[j][0] == "orbits" else "sweeps" for j in todo]
    for k, result in serial(runner).completed(_task, [tasks[j] for j in todo],
                                              stage="bifurcation", parts=parts):
        j = todo[k]
        results[j] = result
        if kept is not None and tasks[j][0] != "orbits":
            kept.save(names[j], _chain_chunk(result))
    if kept is not None:
        kept.finish([n for n, t in zip(names, tasks, strict=True) if t[0] != "orbits"])
    diagrams = []
    for i in imaxes:
        orb = next(r for r, t in zip(results, tasks, strict=True)
                   if t[0] == "orbits" and t[3] == i)
        chains = tuple(r for r, t in zip(results, tasks, strict=True)
                       if t[0] != "orbits" and t[3] == i)
        diagrams.append(BifurcationDiagram(orb, chains, sweep))
    return BifurcationStudy(tuple(diagrams))
