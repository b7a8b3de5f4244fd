"""The landmarks of Fig. 7 and Table III against the paper (model.md §3)."""

from __future__ import annotations

import math

import pytest

from emva import load_params
from emva.bifurcation import (
    OrbitOptions,
    analyse_orbits,
    bifurcation_analysis,
    equilibrium_set,
)
from emva.runner import LocalRunner

FS = 13.9


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def orbits(params):
    return analyse_orbits(params)


def _check_shape(lm) -> None:
    d = lm.to_dict()
    assert set(("K", "interval", "method")) <= set(d)
    lo, hi = d["interval"]
    assert lo <= d["K"] <= hi
    assert hi - lo <= 1e-3
    assert isinstance(d["method"], str) and len(d["method"]) > 20
    assert lm.converged


def test_fold_of_cycles_between_the_papers_gains(orbits):
    fold = orbits.landmarks["fold"]
    _check_shape(fold)
    assert 4.4 < fold.interval[0] and fold.interval[1] < 4.8
    # a saddle-node: the multiplier of the cycle there is 1
    assert fold.details["multiplier"] == pytest.approx(1.0, abs=1e-3)


def test_hopf_at_the_static_friction(orbits):
    hopf = orbits.landmarks["hopf"]
    _check_shape(hopf)
    assert hopf.K == pytest.approx(FS, abs=0.05)
    assert hopf.interval[0] <= FS <= hopf.interval[1]


def test_grazing_and_target_entry_near_the_papers_values(orbits, params):
    grazing = orbits.landmarks["grazing"]
    _check_shape(grazing)
    assert grazing.K == pytest.approx(19.45, abs=0.25)
    entry = orbits.landmarks["target_entry"]
    _check_shape(entry)
    assert entry.K == pytest.approx(16.25, abs=0.25)
    assert entry.x == pytest.approx(6.05e-3, abs=1e-9)


def test_the_stable_cycle_at_the_landmarks(orbits, params):
    """Independent of the bisections: the continued cycle turns at the threshold
    at target entry and at the stop at grazing."""
    entry = orbits.stable_cycles(orbits.landmarks["target_entry"].K)
    assert len(entry) == 1 and entry[0].x == pytest.approx(6.05e-3, abs=2e-9)
    below = orbits.stable_cycles(orbits.landmarks["grazing"].interval[0] - 1e-3)
    assert below and below[0].x < params["plant.x_max"]
    assert below[0].x == pytest.approx(params["plant.x_max"], abs=1e-6)


def test_regions_one_to_four_in_order(orbits):
    regions = orbits.regions
    assert [r.name for r in regions] == ["I", "II", "III", "IV"]
    assert regions[0].interval[0] == 0.0 and regions[-1].interval[1] == 30.0
    for a, b in zip(regions, regions[1:], strict=False):
        assert a.interval[1] == b.interval[0] and a.interval[0] < a.interval[1]
    lm = orbits.landmarks
    assert [r.upper for r in regions[:3]] == ["fold", "hopf", "grazing"]
    assert regions[1].interval == (lm["fold"].K, lm["hopf"].K)


def test_sliding_bifurcation_just_after_the_fold(orbits):
    fold, sliding = orbits.landmarks["fold"], orbits.landmarks["sliding"]
    _check_shape(sliding)
    assert 0.0 < sliding.K - fold.K < 0.05
    # where the unstable cycle ends, it touches the edge of the equilibrium set
    end = orbits.branch.ends[0]
    assert end.reason == "equilibrium set"
    assert end.K == pytest.approx(sliding.K, abs=1e-4)


def test_separatrix_for_every_gain_between_fold_and_hopf(orbits, params):
    sep = orbits.separatrix
    fold, sliding = orbits.landmarks["fold"], orbits.landmarks["sliding"]
    assert sep.K[0] == pytest.approx(fold.interval[1]) and sep.K[-1] == FS
    cyc = sep.kind == "unstable cycle"
    assert cyc.any() and (~cyc).any()
    assert (sep.K[cyc] < sliding.K).all() and (sep.K[~cyc] >= sliding.K).all()
    # a genuine unstable cycle: multiplier > 1, outside the equilibrium set
    assert (sep.multiplier[cyc] > 1.0).all()
    for K, x in zip(sep.K[cyc], sep.x[cyc], strict=True):
        assert x > equilibrium_set(params, K).hi
    # past the sliding bifurcation: the edge of the set, shrinking to x0 at the Hopf point
    w = (FS - sep.K[~cyc]) / params["plant.k"]
    assert sep.x[~cyc] == pytest.approx(params.x0 + w, abs=1e-15)
    assert sep.x[-1] == params.x0
    assert (abs(sep.x[~cyc] - params.x0)[1:] < abs(sep.x[~cyc] - params.x0)[:-1]).all()


def test_stable_and_unstable_multipliers_along_the_branch(orbits):
    b = orbits.branch
    assert len(b.folds) == 1
    i = b.folds[0]
    assert (b.multiplier[: i + 1] > 1.0).all()  # unstable side (ordered from its end)
    assert (b.multiplier[i + 1:] < 1.0).all()
    assert b.ends[1].reason == "stop"


def test_describing_function_misses_the_equilibrium_set(orbits, params):
    """The estimate's unstable cycle lies inside the rest set near the fold:
    it cannot be a basin boundary there, the exact separatrix is."""
    df = orbits.describing
    assert df.fold_K < orbits.landmarks["fold"].K
    assert abs(df.fold_K - orbits.landmarks["fold"].K) < 0.1
    K = 5.0
    unstable = [c for c in df.cycles if not c.stable and abs(c.K - K) < 1.0]
    assert unstable
    for c in unstable:
        assert c.X < (FS - c.K) / params["plant.k"]


def test_table_iii_only_the_grazing_moves_with_imax(params):
    opts = OrbitOptions(separatrix_points=8, describing_points=4, equilibrium_checks=2)
    with LocalRunner(2) as runner:
        study = bifurcation_analysis(params, imax=[12, 14, 16, 18], sweep=None, orbits=opts,
                                     runner=runner)
    rows = study.table_iii()
    assert [r["imax"] for r in rows] == [12, 14, 16, 18]
    for r in rows:
        assert 4.4 < r["fold"] < 4.8
        assert r["hopf"] == pytest.approx(FS, abs=0.05)
        assert [k for k in r if k.startswith("region_")] == [
            "region_I", "region_II", "region_III", "region_IV"]
    for key in ("fold", "hopf"):
        values = [r[key] for r in rows]
        assert max(values) - min(values) < 1e-3
    grazing = [r["grazing"] for r in rows]
    assert all(a > b for a, b in zip(grazing, grazing[1:], strict=False))
    assert grazing[-1] == pytest.approx(19.45, abs=0.25)
    for d in study.diagrams:
        out = d.to_dict()
        assert set(out["landmarks"]) >= {"fold", "hopf", "grazing", "target_entry"}
        assert [r["name"] for r in out["regions"]] == ["I", "II", "III", "IV"]
        assert all(math.isfinite(lm["K"]) for lm in out["landmarks"].values())
