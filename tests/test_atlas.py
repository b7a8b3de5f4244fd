"""The design atlas: landmark curves in a second parameter against brute force."""

from __future__ import annotations

import json

import numpy as np
import pytest

from emva import load_params
from emva.bifurcation import OrbitOptions, analyse_orbits
from emva.bifurcation.atlas import AtlasOptions, design_atlas, regions_at
from emva.bifurcation.atlas_map import brute_force_map
from emva.bifurcation.second import SecondParameter
from emva.cli import main
from emva.runner import LocalRunner

REGION_CURVES = ("fold", "sliding", "hopf", "grazing")


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def atlas(params):
    return design_atlas(params, "friction.scale",
                        AtlasOptions((0.7, 1.3), REGION_CURVES, tol=1e-3))


def test_friction_scale_scales_the_three_forces(params):
    s = SecondParameter.of("friction.scale", params)
    p = s.apply(params, 1.2)
    for k in ("friction.Fc", "friction.Fs", "friction.b"):
        assert p[k] == pytest.approx(1.2 * params[k])
    assert p["friction.vs"] == params["friction.vs"]


def test_hopf_curve_is_the_closed_form(atlas, params):
    c = atlas.curves["hopf"]
    assert np.allclose(c.K, params["friction.Fs"] * c.p)


@pytest.mark.parametrize("param, p_range", [("friction.scale", (0.7, 1.3)),
                                            pytest.param("magnet.Imax", (6.0, 24.0),
                                                         marks=pytest.mark.slow),
                                            ("friction.b", (1.0, 12.0))])
def test_curves_agree_with_the_brute_force_map(param, p_range, params):
    atlas = design_atlas(params, param, AtlasOptions(p_range, REGION_CURVES, tol=1e-3))
    lo, hi = p_range
    ps, ks = np.linspace(lo + 0.03 * (hi - lo), hi - 0.03 * (hi - lo), 5), np.linspace(1, 29, 15)
    amap = brute_force_map(params, param, ps, ks)
    dk = ks[1] - ks[0]
    judged = 0
    for r in amap.rows:
        want = regions_at(atlas, r["p"], r["K"])
        crossed = any(c.at(r["p"]) is not None and abs(c.at(r["p"]) - r["K"]) < dk / 2
                      for c in atlas.curves.values())
        if crossed or not r["settled"]:
            continue
        judged += 1
        assert r["region"] == want, r
    assert judged >= 0.7 * len(amap)


def test_map_resumes_from_its_store_with_the_same_numbers(params, tmp_path):
    ps, ks = [0.8, 1.0, 1.2], [3.0, 10.0, 21.0]
    store = tmp_path / "map.parquet"
    first = brute_force_map(params, "friction.scale", ps[:1], ks, store=store)
    assert (first.computed, first.reused) == (3, 0)
    # the "interrupted" map continues: the first row is read back, not recomputed
    with LocalRunner(2) as runner:
        resumed = brute_force_map(params, "friction.scale", ps, ks, store=store, runner=runner)
    assert (resumed.computed, resumed.reused) == (6, 3)
    fresh = brute_force_map(params, "friction.scale", ps, ks)
    assert resumed.rows == fresh.rows
    again = brute_force_map(params, "friction.scale", ps, ks, store=store)
    assert again.computed == 0 and again.rows == fresh.rows


def test_store_of_another_valve_is_refused(params, tmp_path):
    from emva.errors import EmvaInputError

    store = tmp_path / "map.parquet"
    brute_force_map(params, "friction.scale", [1.0], [5.0], store=store)
    other = params.replace({"plant.k": 1.2e5})
    with pytest.raises(EmvaInputError, match="another parameter set"):
        brute_force_map(other, "friction.scale", [1.0], [5.0], store=store)


def test_band_and_robust_gain(params):
    res = design_atlas(params, "friction.scale",
                       AtlasOptions((0.8, 1.2), ("target_entry", "tk_tmax", "impact_energy"),
                                    tol=1e-3))
    rg = res.robust_gain
    assert rg is not None
    lo, hi = rg["p_range"]
    assert lo <= 1.0 <= hi
    for b in res.band:
        if lo <= b["p"] <= hi:
            assert b["k_low"] <= rg["K"] <= b["k_high"]
    # the specification's lower end rises with friction
    lows = [b["k_low"] for b in res.band]
    assert all(a < b for a, b in zip(lows, lows[1:], strict=False))


def test_cli_atlas_json(capsys, tmp_path):
    fig = tmp_path / "atlas.png"
    code = main(["atlas", "--param", "plant.k", "--range", "9e4", "1.1e5", "--curves", "hopf",
                 "grazing", "--json", "--workers", "1", "--plot", str(fig)])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) >= {"curves", "band", "robust_gain", "codim2"}
    assert all({"p", "K", "bracket"} <= set(q) for q in d["curves"]["grazing"])
    assert fig.stat().st_size > 0


def test_cli_atlas_bad_parameter(capsys):
    assert main(["atlas", "--param", "plant.nothing", "--curves", "hopf"]) == 2
    assert "second parameter" in capsys.readouterr().err


@pytest.mark.slow
def test_curve_points_match_the_one_parameter_analysis(params):
    # at 10 values of p every curve has a point; the landmark of the one-parameter
    # analysis there (what `emva bifurcation --no-sweep` prints) lies in its bracket
    ps = tuple(float(p) for p in np.linspace(0.72, 1.28, 10))
    res = design_atlas(params, "friction.scale",
                       AtlasOptions((0.7, 1.3), REGION_CURVES + ("target_entry",), tol=1e-4,
                                    p_points=ps))
    second = SecondParameter.of("friction.scale", params)
    for p in ps:
        orb = analyse_orbits(second.apply(params, p),
                             OrbitOptions(tol=1e-5, separatrix_points=8, describing_points=2,
                                          equilibrium_checks=1))
        for name in ("fold", "sliding", "hopf", "grazing", "target_entry"):
            curve = res.curves[name]
            lm = orb.landmarks[name]
            point = next((q for q in curve.points if abs(q.p - p) < 1e-12), None)
            if point is None or lm.K is None:
                continue
            lo, hi = point.bracket
            assert lo - 1e-9 <= lm.interval[1] and lm.interval[0] <= hi + 1e-9, \
                (name, p, point, lm.interval)


def test_map_and_curves_on_dask_match_local(params, tmp_path):
    distributed = pytest.importorskip("distributed")
    from emva.runner import make_runner

    ps, ks = [0.9, 1.1], [4.0, 15.0, 25.0]
    serial = brute_force_map(params, "friction.scale", ps, ks)
    opts = AtlasOptions((0.9, 1.1), ("grazing",), tol=1e-3, steps=4)
    local = design_atlas(params, "friction.scale", opts)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        with make_runner(scheduler=cluster.scheduler_address) as runner:
            on_dask = brute_force_map(params, "friction.scale", ps, ks, runner=runner,
                                      store=tmp_path / "dask.parquet")
            curves = design_atlas(params, "friction.scale", opts, runner=runner)
    assert on_dask.rows == serial.rows
    assert curves.curves["grazing"].to_list() == local.curves["grazing"].to_list()
