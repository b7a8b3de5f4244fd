"""Practical identifiability: standard errors, correlations and profiles of J.

Linearised statistics come from the Jacobian ``G`` of the residuals in
``z = ln(theta/base)`` at the optimum. With ``s^2 = J / (N - p)`` the
covariance of ``z`` is ``s^2 (G^T G)^-1`` (pseudo-inverse; directions the
data do not see get an infinite variance), and the standard error of
``theta`` is ``theta * se(z)`` (delta method).

A profile of ``J`` along one parameter fixes it on a grid across its search
range and re-optimises the others. Its 95 % interval is the set where
``J_profile - J_min <= 3.84 s^2`` (chi-square, one degree of freedom); an
interval that reaches an end of the search range means the data do not
bound that parameter there.

The start position of each run is a nuisance parameter with a prior (see
:class:`~.problem.Problem`); its columns are part of the Jacobian, so the
standard errors include what the start positions leave uncertain.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .problem import Evaluator, Problem

__all__ = ["Linearised", "Profile", "jacobian", "linearised", "profiles", "CHI2_95"]

#: 95 % quantile of the chi-square distribution with one degree of freedom.
CHI2_95 = 3.841458820694124


def jacobian(ev: Evaluator, z: np.ndarray, u: np.ndarray, step: float = 1e-4,
             step_u: float = 0.01) -> np.ndarray:
    """Jacobian of :meth:`Problem.residuals` in ``(z, u)``.

    Columns of ``z`` by central differences (every run each time); columns of
    the start shifts ``u`` (µm) by central differences of the one run each
    moves, plus their diagonal prior rows. Parallel over columns. The steps
    are small because a run that starts just above its threshold responds
    to ``Fs`` and to its start position only through the margin
    ``K + k (x0 - x_start) sgn - Fs``, which may be a few mN.
    """
    problem = ev.problem
    pts = []
    for i in range(z.size):
        for sgn in (1.0, -1.0):
            zz = z.copy()
            zz[i] += sgn * step
            pts.append((zz, u))
    cols = ev.map(_residuals, pts, stage="jacobian")
    R = u.size
    G = np.zeros((problem.n_residuals + R, z.size + R))
    for i in range(z.size):
        G[:, i] = (cols[2 * i] - cols[2 * i + 1]) / (2 * step)
    slices = problem.run_slices()
    runs = ev.map(_run_residuals, [(z, k, float(u[k]), step_u) for k in range(R)],
                  evaluations_each=lambda _r: 0, stage="jacobian")
    ev.extra_runs += 2 * R
    for k, (plus, base) in enumerate(runs):
        G[slices[k], z.size + k] = (plus - base) / (2 * step_u)
        G[problem.n_residuals + k, z.size + k] = problem.prior_scale[k]
    return G


def _residuals(problem: Problem, zu: tuple[np.ndarray, np.ndarray | None]) -> np.ndarray:
    return problem.residuals(*zu)


def _run_residuals(problem: Problem, task: tuple[np.ndarray, int, float, float]
                   ) -> tuple[np.ndarray, np.ndarray]:
    z, k, u, h = task
    return problem.run_residuals(z, k, u + h), problem.run_residuals(z, k, u - h)


@dataclass(frozen=True)
class Linearised:
    """Covariance of ``z``, standard errors of ``theta`` and correlations."""

    s2: float
    cov_z: np.ndarray
    stderr: np.ndarray
    rel_stderr: np.ndarray
    correlation: np.ndarray
    singular_values: np.ndarray


def linearised(G: np.ndarray, s2: float, values: np.ndarray, rcond: float = 1e-9
               ) -> Linearised:
    """Statistics of the first ``values.size`` columns (the fitted ``z``;
    the others are nuisances) from the Jacobian ``G`` and the residual
    variance ``s2``."""
    p = values.size
    # column scaling so that the rank decision does not depend on units
    norms = np.linalg.norm(G, axis=0)
    scale = np.where(norms > 0, norms, 1.0)
    _, S, Vt = np.linalg.svd(G / scale, full_matrices=False)
    keep = S > rcond * (S[0] if S.size and S[0] > 0 else 1.0)
    inv = np.where(keep, 1.0 / np.where(keep, S, 1.0) ** 2, np.inf)
    V = Vt.T
    with np.errstate(invalid="ignore"):
        cov_scaled = (V * inv) @ V.T if np.all(keep) else _with_null(V, inv, keep)
    cov = cov_scaled / np.outer(scale, scale) * s2
    cov = np.where(np.outer(norms > 0, norms > 0), cov, np.inf)[:p, :p]
    var = np.diag(cov).copy()
    se_z = np.sqrt(np.where(var >= 0, var, np.inf))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se_z, se_z)
    corr = np.where(np.isfinite(corr), corr, np.nan)
    np.fill_diagonal(corr, 1.0)
    se = np.abs(values) * se_z
    return Linearised(s2, cov, se, se_z, corr, S)


def _with_null(V: np.ndarray, inv: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Covariance with unseen directions: infinite along every parameter that
    takes part in a null direction, finite elsewhere."""
    finite = (V[:, keep] * inv[keep]) @ V[:, keep].T
    involved = np.any(np.abs(V[:, ~keep]) > 1e-6, axis=1)
    finite[involved, :] = np.inf
    finite[:, involved] = np.inf
    return finite


@dataclass(frozen=True)
class Profile:
    """``J`` along one parameter, the others re-optimised."""

    name: str
    values: np.ndarray
    J: np.ndarray
    J_min: float
    threshold: float
    interval: tuple[float, float]
    reaches_lower: bool
    reaches_upper: bool
    best_z: np.ndarray

    @property
    def bounded(self) -> bool:
        """Whether the 95 % interval stays inside the search range."""
        return not (self.reaches_lower or self.reaches_upper)

    def to_dict(self) -> dict:
        return {"values": self.values.tolist(), "J": self.J.tolist(),
                "threshold": self.threshold, "interval": list(self.interval),
                "bounded": self.bounded}


def _profile_point(problem: Problem,
                   task: tuple[int, float, np.ndarray, np.ndarray, int]
                   ) -> tuple[float, np.ndarray, int]:
    i, zi, z_start, u, max_nfev = task
    free = [j for j in range(z_start.size) if j != i]
    if not free:
        z = z_start.copy()
        z[i] = zi
        return problem.data_cost(problem.residuals(z, u)), z, 1
    counter = [0]
    space = problem.space

    def point(y: np.ndarray) -> np.ndarray:
        z = space.from_unbounded(np.r_[y[:i], 0.0, y[i:]])
        z[i] = zi
        return z

    def fun(y: np.ndarray) -> np.ndarray:
        counter[0] += 1
        return problem.residuals(point(y), u)[: problem.n_residuals]

    y0 = space.to_unbounded(z_start)[free]
    sol = least_squares(fun, y0, method="lm", diff_step=1e-3, max_nfev=max_nfev)
    return float(sol.cost * 2), point(sol.x), counter[0]


def profiles(ev: Evaluator, z_hat: np.ndarray, u_hat: np.ndarray, J_min: float, s2: float,
             points: int, max_nfev: int = 60) -> list[Profile]:
    """Profiles of the data cost; the start shifts stay at ``u_hat``."""
    space = ev.problem.space
    tasks, index = [], []
    for i in range(space.size):
        grid = np.unique(np.r_[np.linspace(space.lower[i], space.upper[i], points), z_hat[i]])
        for zi in grid:
            tasks.append((i, float(zi), z_hat, u_hat, max_nfev))
            index.append(i)
    # one task per point: each is a local fit of its own
    results = ev.map(_profile_point, tasks, evaluations_each=lambda r: r[2], stage="profiles",
                     tasks=len(tasks))
    out = []
    thr = CHI2_95 * s2
    for i, name in enumerate(space.names):
        rows = [(t[1], r[0], r[1]) for t, r, k in zip(tasks, results, index, strict=True)
                if k == i]
        zs = np.array([r[0] for r in rows])
        Js = np.array([r[1] for r in rows])
        best = rows[int(np.argmin(Js))][2]
        j_ref = min(J_min, float(Js.min()))
        inside = Js - j_ref <= thr
        lo, hi = _interval(zs, Js - j_ref, thr)
        vals = space.base[i] * np.exp(zs)
        out.append(Profile(
            name=name, values=vals, J=Js, J_min=j_ref, threshold=thr,
            interval=(float(space.base[i] * np.exp(lo)), float(space.base[i] * np.exp(hi))),
            reaches_lower=bool(inside[0]), reaches_upper=bool(inside[-1]), best_z=best))
    return out


def _interval(z: np.ndarray, dJ: np.ndarray, thr: float) -> tuple[float, float]:
    """Outermost crossings of ``dJ = thr`` around the minimum (linear interpolation)."""
    k = int(np.argmin(dJ))
    lo = z[0]
    for j in range(k, 0, -1):
        if dJ[j - 1] > thr:
            a, b = dJ[j - 1], dJ[j]
            lo = z[j - 1] + (z[j] - z[j - 1]) * (a - thr) / (a - b) if a != b else z[j]
            break
    hi = z[-1]
    for j in range(k, z.size - 1):
        if dJ[j + 1] > thr:
            a, b = dJ[j], dJ[j + 1]
            hi = z[j] + (z[j + 1] - z[j]) * (thr - a) / (b - a) if a != b else z[j]
            break
    return float(lo), float(hi)
