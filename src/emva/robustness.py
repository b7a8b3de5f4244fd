"""Robustness of the tuned key-on to uncertain parameters (Fig. 14 and beyond).

* :func:`friction_corners` -- the paper's test: ``Fc, Fs, vs, b`` varied by
  ``±range`` together, all 16 corners plus the nominal set, each key-on run
  with its ``t_k`` and verdict.
* :func:`monte_carlo` -- distributions over any parameters, declared in a
  TOML file (:func:`load_distributions`), seeded; the probability of meeting
  the specification against the gain with a Wilson 95 % band, and the gain
  that maximises it. Chunks of samples are tasks of a runner (local
  processes or a dask.distributed cluster); the samples are drawn in the
  caller from the seed, so every runner gives the same numbers.
"""

from __future__ import annotations

import csv
import itertools
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import DataFileError, ParameterError
from .keyon import KeyOnResult, keyon
from .params import SCHEMA, Params
from .runner import Runner, serial
from .simulate import Plant
from .store import Chunk, ChunkStore

__all__ = [
    "CornerCase", "CornerResult", "Distribution", "MonteCarloResult", "friction_corners",
    "load_distributions", "monte_carlo",
]

FRICTION_KEYS = ("friction.Fc", "friction.Fs", "friction.vs", "friction.b")


@dataclass(frozen=True)
class CornerCase:
    label: str
    scale: dict[str, float]  # key -> factor applied to the nominal value
    params: Params
    result: KeyOnResult


@dataclass(frozen=True)
class CornerResult:
    """Nominal set and every corner of the friction box, with key-on results."""

    K: float
    imax: float
    rel: float
    cases: list[CornerCase]

    @property
    def all_ok(self) -> bool:
        return all(c.result.spec_ok for c in self.cases)

    def rows(self) -> list[dict]:
        out = []
        for c in self.cases:
            row = {"case": c.label, **{k.split(".")[1]: c.params[k] for k in FRICTION_KEYS}}
            row.update({"reached": c.result.reached, "t_k": c.result.t_k,
                        "spec_ok": c.result.spec_ok})
            out.append(row)
        return out

    def to_dict(self) -> dict:
        return {"K": self.K, "imax": self.imax, "range": self.rel, "all_ok": self.all_ok,
                "cases": self.rows()}

    def to_csv(self, path: str | Path) -> None:
        _write_rows(path, self.rows())

    def plot(self, path=None):
        from .plotting.robustness import plot_corners

        return plot_corners(self, path)


def _write_rows(path: str | Path, rows: list[dict]) -> None:
    with Path(path).open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _corner_task(args: tuple) -> KeyOnResult:
    p, K, samples = args
    return keyon(p, K, catch=False, samples=samples, t_end=1.5 * p["target.t_max"])


def friction_corners(params: Params, K: float = 22.0, *, imax: float | None = None,
                     rel: float = 0.2, samples: int = 4001,
                     runner: Runner | None = None) -> CornerResult:
    """The paper's robustness test at gain ``K`` (Fig. 14); the 17 key-on
    runs are tasks of ``runner`` (default: here)."""
    if not (0 < rel < 1):
        raise ParameterError(f"--range {rel:g}: expected a fraction in (0, 1)")
    if imax is not None:
        params = params.replace({"magnet.Imax": float(imax)})
    cases = []
    signs = [(0, 0, 0, 0), *itertools.product((-1, 1), repeat=4)]
    for sign in signs:
        scale = {k: 1.0 + s * rel for k, s in zip(FRICTION_KEYS, sign, strict=True)}
        label = "nominal" if not any(sign) else "".join("+" if s > 0 else "-" for s in sign)
        try:
            p = params.replace({k: params[k] * f for k, f in scale.items()})
        except ParameterError:
            # Fs would fall below Fc: static friction cannot be below sliding
            p = params.replace({**{k: params[k] * f for k, f in scale.items()},
                                "friction.Fs": params["friction.Fc"] * scale["friction.Fc"]})
        cases.append((label, scale, p))
    runs = serial(runner).map(_corner_task, [(p, float(K), samples) for _, _, p in cases],
                              stage="corners")
    cases = [CornerCase(label, scale, p, r) for (label, scale, p), r in zip(cases, runs,
                                                                             strict=True)]
    return CornerResult(K=float(K), imax=params["magnet.Imax"], rel=rel, cases=cases)


# -- Monte Carlo -------------------------------------------------------------
@dataclass(frozen=True)
class Distribution:
    """One uncertain parameter: ``normal`` (mean, std), ``uniform`` (low,
    high) or ``lognormal`` (median, sigma of the log)."""

    key: str
    kind: str
    a: float
    b: float

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.kind == "normal":
            return rng.normal(self.a, self.b, n)
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b, n)
        return self.a * np.exp(rng.normal(0.0, self.b, n))


_DIST_FIELDS = {"normal": ("mean", "std"), "uniform": ("low", "high"),
                "lognormal": ("median", "sigma")}


def load_distributions(path: str | Path, params: Params) -> tuple[list[Distribution], dict]:
    """Read a distribution file. Layout::

        seed = 1            # optional
        samples = 1000      # optional
        [friction.Fc]
        dist = "normal"     # normal | uniform | lognormal
        std = 0.4           # or rel_std = 0.1 (fraction of the nominal value)
        # mean defaults to the nominal value of the parameter set
        [friction.b]
        dist = "uniform"
        rel = 0.2           # low/high = nominal * (1 -+ rel), or give low, high
    """
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{path}: cannot read the distribution file ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise DataFileError(f"{path}: not a valid TOML file ({exc})") from None
    settings = {k: raw.pop(k) for k in ("seed", "samples") if k in raw}
    for k, v in settings.items():
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if k == "samples" else 0):
            raise DataFileError(f"{path}: {k} = {v!r}: expected a non-negative integer")
    dists = []
    for section, keys in raw.items():
        if section not in SCHEMA or not isinstance(keys, dict):
            raise DataFileError(f"{path}: [{section}.KEY] tables name parameters, e.g. "
                                f"[friction.Fc]; unknown section {section!r}")
        for key, spec in keys.items():
            dotted = f"{section}.{key}"
            try:
                nominal = params[dotted]
            except KeyError:
                raise DataFileError(f"{path}: [{dotted}]: unknown parameter") from None
            if not isinstance(nominal, float) or not isinstance(spec, dict):
                raise DataFileError(f"{path}: [{dotted}]: only numeric parameters can vary")
            dists.append(_parse_dist(path, dotted, nominal, spec))
    if not dists:
        raise DataFileError(f"{path}: no distributions declared (add e.g. [friction.Fc])")
    return dists, settings


def _parse_dist(path: Path, dotted: str, nominal: float, spec: dict) -> Distribution:
    kind = spec.get("dist")
    if kind not in _DIST_FIELDS:
        raise DataFileError(f"{path}: [{dotted}] dist = {kind!r}: expected one of "
                            f"{', '.join(_DIST_FIELDS)}")
    allowed = {"dist", "rel", "rel_std", *_DIST_FIELDS[kind]}
    extra = set(spec) - allowed
    if extra:
        raise DataFileError(f"{path}: [{dotted}] unknown key {sorted(extra)[0]!r} for a "
                            f"{kind} distribution; allowed: {', '.join(sorted(allowed))}")
    for k, v in spec.items():
        if k != "dist" and (isinstance(v, bool) or not isinstance(v, int | float)
                            or not math.isfinite(v)):
            raise DataFileError(f"{path}: [{dotted}] {k} = {v!r}: expected a finite number")
    if kind == "normal":
        a = float(spec.get("mean", nominal))
        b = float(spec["std"]) if "std" in spec else float(spec.get("rel_std", -1)) * abs(a)
        if b <= 0:
            raise DataFileError(f"{path}: [{dotted}] needs std > 0 (or rel_std > 0)")
    elif kind == "uniform":
        rel = spec.get("rel")
        a = float(spec.get("low", nominal * (1 - rel) if rel is not None else math.nan))
        b = float(spec.get("high", nominal * (1 + rel) if rel is not None else math.nan))
        if not a < b:
            raise DataFileError(f"{path}: [{dotted}] needs low < high (or rel > 0)")
    else:
        a = float(spec.get("median", nominal))
        b = float(spec.get("sigma", spec.get("rel_std", -1)))
        if a <= 0 or b <= 0:
            raise DataFileError(f"{path}: [{dotted}] needs median > 0 and sigma > 0")
    return Distribution(dotted, kind, a, b)


def _wilson(k: np.ndarray, n: int, z: float = 1.96) -> tuple[np.ndarray, np.ndarray]:
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # exact ends at p = 0 and p = 1 (the formula gives them up to rounding)
    return np.where(k == 0, 0.0, centre - half), np.where(k == n, 1.0, centre + half)


@dataclass(frozen=True)
class MonteCarloResult:
    gains: np.ndarray
    ok: np.ndarray  # (samples, gains) boolean: spec met
    t_k: np.ndarray  # (samples, gains)
    samples: dict[str, np.ndarray]
    seed: int
    rejected: int  # draws outside the valid parameter space, redrawn
    settings: dict = field(default_factory=dict)

    @property
    def probability(self) -> np.ndarray:
        return self.ok.mean(axis=0)

    @property
    def band(self) -> tuple[np.ndarray, np.ndarray]:
        return _wilson(self.ok.sum(axis=0), self.ok.shape[0])

    @property
    def best_gain(self) -> float:
        p = self.probability
        best = np.flatnonzero(p == p.max())
        # among equally good gains the middle of the plateau is the most robust
        return float(self.gains[best[best.size // 2]])

    def to_dict(self) -> dict:
        lo, hi = self.band
        return {"seed": self.seed, "samples": int(self.ok.shape[0]), "rejected": self.rejected,
                "computed": self.settings.get("computed", int(self.ok.shape[0])),
                "resumed": self.settings.get("resumed", 0),
                "best_gain": self.best_gain,
                "gains": [{"K": float(k), "p": float(p), "lo": float(a), "hi": float(b)}
                          for k, p, a, b in zip(self.gains, self.probability, lo, hi,
                                                strict=True)]}

    def to_csv(self, path: str | Path) -> None:
        lo, hi = self.band
        _write_rows(path, [{"K": k, "p": p, "lo": a, "hi": b}
                           for k, p, a, b in zip(self.gains, self.probability, lo, hi,
                                                 strict=True)])

    def plot(self, path=None):
        from .plotting.robustness import plot_monte_carlo

        return plot_monte_carlo(self, path)


def _draw(params: Params, dists: list[Distribution], n: int, seed: int):
    rng = np.random.default_rng(seed)
    values = {d.key: np.empty(n) for d in dists}
    sets: list[Params] = []
    rejected = 0
    while len(sets) < n:
        draw = {d.key: float(d.sample(rng, 1)[0]) for d in dists}
        try:
            sets.append(params.replace(draw))
        except ParameterError:
            rejected += 1
            if rejected > 100 * n:
                raise ParameterError("the distributions put almost every sample outside the "
                                     "valid parameter space (e.g. Fs < Fc)") from None
            continue
        for k, v in draw.items():
            values[k][len(sets) - 1] = v
    return sets, values, rejected


def _run_chunk(args: tuple) -> tuple[np.ndarray, np.ndarray]:
    sets, gains, target = args
    ok = np.zeros((len(sets), len(gains)), dtype=bool)
    tk = np.full((len(sets), len(gains)), np.nan)
    for i, p in enumerate(sets):
        plant = Plant.from_params(p)
        for j, K in enumerate(gains):
            r = keyon(p, float(K), target=target, catch=False, samples=2,
                      keep_trajectory=False, t_end=1.05 * p["target.t_max"], plant=plant)
            ok[i, j], tk[i, j] = r.spec_ok, r.t_k
    return ok, tk


def _run_key(params: Params, dists: list[Distribution], gains: np.ndarray, samples: int,
             seed: int, target: str, chunk: int) -> dict:
    """The inputs that define a Monte Carlo run (a resumed run must match)."""
    from . import __version__

    return {"kind": "monte_carlo", "version": __version__, "params": params.digest(),
            "seed": int(seed),
            "samples": int(samples), "chunk": int(chunk), "target": target,
            "gains": [float(k) for k in gains],
            "distributions": [[d.key, d.kind, d.a, d.b] for d in dists]}


def _chunk_rows(first: int, ok: np.ndarray, tk: np.ndarray, gains: np.ndarray,
                values: dict[str, np.ndarray]) -> Chunk:
    """One chunk as tidy rows: sample, K, spec_ok, t_k and the drawn values."""
    n, m = ok.shape
    sample = np.repeat(np.arange(first, first + n), m)
    cols = {"sample": sample, "K": np.tile(gains, n), "spec_ok": ok.ravel(),
            "t_k": tk.ravel()}
    cols.update({k: v[sample] for k, v in values.items()})
    return Chunk(cols)


def _chunk_arrays(c: Chunk, m: int) -> tuple[np.ndarray, np.ndarray]:
    return (np.asarray(c.columns["spec_ok"], dtype=bool).reshape(-1, m),
            np.asarray(c.columns["t_k"], dtype=float).reshape(-1, m))


def monte_carlo(
    params: Params,
    dists: list[Distribution],
    gains: Sequence[float],
    *,
    samples: int = 1000,
    seed: int = 0,
    target: str | None = None,
    runner: Runner | None = None,
    chunk: int = 50,
    store: str | Path | None = None,
) -> MonteCarloResult:
    """Probability of meeting the spec against ``K`` over random parameter sets.

    The samples run in chunks of ``chunk``, each a task of ``runner``
    (default: here). With ``store`` (a ``.parquet`` path) every finished
    chunk is kept as it completes, and a run with the same inputs (parameter
    set, distributions, gains, samples, seed, chunk) continues from the
    chunks already there instead of computing them again; the file ends as
    one tidy table (sample, K, spec_ok, t_k and the drawn values).
    """
    if samples < 1:
        raise ParameterError(f"samples = {samples}: expected at least 1")
    if chunk < 1:
        raise ParameterError(f"chunk = {chunk}: expected at least 1")
    gains = np.asarray([float(k) for k in gains])
    target = target or params["target.stop"]
    sets, values, rejected = _draw(params, dists, samples, seed)
    starts = list(range(0, samples, chunk))
    names = [f"samples-{i:07d}" for i in starts]
    kept = None
    done: dict[str, Chunk] = {}
    if store is not None:
        kept = ChunkStore(store, _run_key(params, dists, gains, samples, seed, target, chunk))
        done = kept.load()
    todo = [j for j, n in enumerate(names) if n not in done]
    jobs = [(sets[starts[j]:starts[j] + chunk], gains, target) for j in todo]
    for k, (ok, tk) in serial(runner).completed(_run_chunk, jobs, stage="monte carlo"):
        j = todo[k]
        done[names[j]] = c = _chunk_rows(starts[j], ok, tk, gains, values)
        if kept is not None:
            kept.save(names[j], c)
    if kept is not None:
        kept.finish(names)
    computed = sum(len(j[0]) for j in jobs)
    arrays = [_chunk_arrays(done[n], gains.size) for n in names]
    ok = np.concatenate([a[0] for a in arrays])
    tk = np.concatenate([a[1] for a in arrays])
    return MonteCarloResult(gains=gains, ok=ok, t_k=tk, samples=values, seed=seed,
                            rejected=rejected,
                            settings={"target": target, "chunk": chunk,
                                      "computed": computed, "resumed": samples - computed,
                                      "notice": kept.notice if kept is not None else None})
