"""Brute-force sweeps: state continuation, Poincaré sampling, the tidy table,
and agreement with the continued stable branch."""

from __future__ import annotations

import numpy as np
import pytest

from emva import load_params
from emva.bifurcation import (
    OrbitOptions,
    PoincareTable,
    ReturnMap,
    SweepOptions,
    analyse_orbits,
    bifurcation_analysis,
    run_chain,
    sweep,
)
from emva.bifurcation.landmarks import _max_gain
from emva.bifurcation.table import COLUMNS
from emva.errors import EmvaInputError

FS = 13.9


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def coarse(params):
    """Both directions on a 0.5 N grid (the judged 0.3 s transient, 40 samples)."""
    return sweep(params, options=SweepOptions(dk=0.5))


@pytest.fixture(scope="module")
def orbits(params):
    return analyse_orbits(params, OrbitOptions(separatrix_points=8, describing_points=4,
                                               equilibrium_checks=2))


def _classes(table, direction):
    sel = table.select(direction=direction)
    out = {}
    for K in np.unique(sel.K):
        kinds = set(sel.kind[sel.K == K])
        out[float(K)] = "impact" if "impact" in kinds else ("rest" if kinds == {"rest"}
                                                            else "cycle")
    return out


def test_table_is_tidy(coarse, params):
    table = coarse.table
    assert len(coarse.chains) == 2 and coarse.runs == 2 * 61
    assert set(np.unique(table.direction)) == {"forward", "backward"}
    assert set(np.unique(table.kind)) <= {"turn", "impact", "rest"}
    assert (table.imax == params["magnet.Imax"]).all()
    for K in np.unique(table.K):
        n = np.count_nonzero((table.K == K) & (table.direction == "forward"))
        assert n in (1, 40)  # a rest point, or the last 40 Poincaré points
    moving = table.kind != "rest"
    assert (table.t[moving] >= 0.3).all()
    assert (table.v[table.kind == "turn"] == 0.0).all()


def test_forward_sweep_rests_until_the_hopf_point_then_oscillates(coarse, params):
    fwd = _classes(coarse.table, "forward")
    assert all(c == "rest" for K, c in fwd.items() if K <= FS)
    assert all(c in ("cycle", "impact") for K, c in fwd.items() if K > FS)
    chain = coarse.chain(params["magnet.Imax"], "forward")
    # the deterministic kernel keeps x0 for K > Fs: the sweep perturbs there, once
    assert chain.perturbed == (14.0,)
    rest = coarse.table.select(direction="forward", kind="rest")
    assert (rest.x == params.x0).all()


def test_backward_sweep_keeps_the_cycle_down_to_the_fold(coarse, orbits):
    fold = orbits.landmarks["fold"].K
    bwd = _classes(coarse.table, "backward")
    fwd = _classes(coarse.table, "forward")
    bistable = [K for K in bwd if fold + 0.3 < K < FS]
    assert bistable and all(bwd[K] == "cycle" and fwd[K] == "rest" for K in bistable)
    assert all(c == "rest" for K, c in bwd.items() if K < fold - 0.3)
    grazing = orbits.landmarks["grazing"].K
    for classes in (bwd, fwd):
        assert all(c == "impact" for K, c in classes.items() if K > grazing)
        assert all(c != "impact" for K, c in classes.items() if K < grazing)


def test_brute_force_agrees_with_the_continued_stable_branch(coarse, orbits, params):
    rmap = ReturnMap(params)
    table = coarse.table
    fold, grazing = orbits.landmarks["fold"].K, orbits.landmarks["grazing"].K
    compared = 0
    for K in np.unique(table.K):
        if not fold + 0.3 < K < grazing:
            continue
        cycles = [c for c in orbits.branch.cycles_at(rmap, K) if c.stable]
        assert len(cycles) == 1
        cyc = cycles[0]
        for direction in ("forward", "backward"):
            if K in coarse.chain(params["magnet.Imax"], direction).perturbed:
                continue  # that run spends part of its transient growing from x0 + 1 nm
            sel = table.select(direction=direction).take(table.select(direction=direction).K
                                                         == K)
            if not len(sel) or sel.kind[0] == "rest":
                continue
            upper = sel.x[sel.x > params.x0]
            lower = sel.x[sel.x < params.x0]
            assert np.max(np.abs(upper - cyc.x)) < 1e-6
            assert np.max(np.abs(lower - cyc.x_half)) < 1e-6
            compared += 1
    assert compared >= 35


def test_a_transient_shows_the_ghost_of_a_cycle_below_the_fold(params, orbits):
    """Just below the fold the backward sweep still oscillates after 0.3 s; the
    return map proves no cycle exists there (every orbit loses amplitude)."""
    fold = orbits.landmarks["fold"]
    K = round(fold.interval[0] - 0.006, 3)
    chain = run_chain(params, "backward", SweepOptions(kmin=K, kmax=4.8, dk=4.8 - K))
    ghost = chain.table.select(K=K)
    assert set(ghost.kind) == {"turn"}
    rmap = ReturnMap(params)
    best, _ = _max_gain(rmap, K, fold.x - 1e-5, fold.x + 1e-5)
    assert best < 0.0


def test_csv_and_parquet_roundtrip(coarse, tmp_path):
    table = coarse.table
    for name in ("points.csv", "points.parquet"):
        path = coarse.write(tmp_path / name)
        back = PoincareTable.read(path)
        assert len(back) == len(table)
        for c in COLUMNS:
            if c in ("direction", "kind"):
                assert list(back.__getattribute__(c)) == list(table.__getattribute__(c))
            else:
                assert np.array_equal(getattr(back, c), getattr(table, c))
    import pyarrow.parquet as pq

    assert pq.read_table(tmp_path / "points.parquet").column_names == list(COLUMNS)
    with pytest.raises(EmvaInputError, match=r"\.csv or \.parquet"):
        coarse.write(tmp_path / "points.txt")


def test_sweep_estimates_bracket_the_return_map_landmarks(params):
    study = bifurcation_analysis(
        params, sweep=SweepOptions(kmin=13.0, kmax=20.0, dk=0.25, samples=20),
        orbits=OrbitOptions(separatrix_points=6, describing_points=4, equilibrium_checks=2))
    d = study.diagrams[0]
    est = d.to_dict()["sweep"]["estimates"]
    for key in ("hopf", "grazing", "target_entry"):
        lo, hi = est[key]["interval"]
        assert lo <= d.landmarks[key].K <= hi


def test_bad_sweep_options_say_what_is_allowed():
    with pytest.raises(EmvaInputError, match="dk"):
        SweepOptions(dk=0.0)
    with pytest.raises(EmvaInputError, match="kmax"):
        SweepOptions(kmin=5.0, kmax=1.0)
    with pytest.raises(EmvaInputError, match="direction"):
        SweepOptions().gains("sideways")
