"""Tuning (Table IV) and robustness (Fig. 14, Monte Carlo) against the paper."""

from __future__ import annotations

import json

import numpy as np
import pytest

import emva
from emva.cli import main
from emva.robustness import friction_corners, load_distributions, monte_carlo
from emva.runner import LocalRunner, make_runner
from emva.tuning import ImpactLimit, attractor_impact_speed, tune

UNIFORM_20 = """
seed = 7
[friction.Fc]
dist = "uniform"
rel = 0.2
[friction.Fs]
dist = "uniform"
rel = 0.2
[friction.vs]
dist = "uniform"
rel = 0.2
[friction.b]
dist = "uniform"
rel = 0.2
"""


@pytest.fixture(scope="module")
def params() -> emva.Params:
    return emva.load_params()


@pytest.fixture(scope="module")
def table_iv(params):
    with LocalRunner(2) as runner:
        return tune(params, (12.0, 14.0, 16.0, 18.0), runner=runner)


def test_interval_at_18A_starts_at_paper_value(table_iv):
    i18 = next(i for i in table_iv.intervals if i.imax == 18.0)
    assert abs(i18.k_min - 17.6) <= 0.4
    lo, hi = i18.k_min_bracket
    assert hi - lo <= 0.05 and lo <= i18.k_min <= hi
    assert i18.limited_by == "impact_energy"


def test_common_interval_contains_paper_choice(table_iv):
    assert table_iv.common is not None
    lo, hi = table_iv.common
    assert lo <= 19.0 and hi >= 22.0


def test_upper_end_moves_down_with_current(table_iv):
    # a stronger power stage reaches the impacting regime at a lower gain
    k_max = [i.k_max for i in sorted(table_iv.intervals, key=lambda i: i.imax)]
    assert all(a > b for a, b in zip(k_max, k_max[1:], strict=False))


def test_bisection_agrees_with_fine_sweep(params, table_iv):
    i18 = next(i for i in table_iv.intervals if i.imax == 18.0)
    p = params.replace({"magnet.Imax": 18.0})
    limit = ImpactLimit()
    v_lim = limit.speed_limit(p)
    fine = np.arange(i18.k_min - 0.3, i18.k_min + 0.3, 0.02)

    def admissible(K: float) -> bool:
        r = emva.keyon(p, K, catch=False, samples=2, t_end=0.105)
        return r.spec_ok and attractor_impact_speed(p, K, limit) <= v_lim

    first = next(float(K) for K in fine if admissible(float(K)))
    assert abs(first - i18.k_min) <= 0.05
    fine_hi = np.arange(i18.k_max - 0.2, i18.k_max + 0.2, 0.02)
    last = [float(K) for K in fine_hi if admissible(float(K))][-1]
    assert abs(last - i18.k_max) <= 0.05


def test_every_friction_corner_enters_within_t_max(params):
    result = friction_corners(params, 22.0, imax=18.0, samples=2)
    assert len(result.cases) == 17 and result.cases[0].label == "nominal"
    assert result.all_ok
    assert all(c.result.reached and c.result.t_k <= 0.1 for c in result.cases)
    # more dissipation delays the key-on
    nominal = result.cases[0].result.t_k
    assert max(c.result.t_k for c in result.cases) > nominal


def test_monte_carlo_agrees_with_corners_and_is_seeded(params, tmp_path):
    f = tmp_path / "d.toml"
    f.write_text(UNIFORM_20)
    dists, settings = load_distributions(f, params)
    assert settings["seed"] == 7 and len(dists) == 4
    a = monte_carlo(params, dists, [16.0, 22.0], samples=60, seed=7)
    with LocalRunner(2) as runner:
        b = monte_carlo(params, dists, [16.0, 22.0], samples=60, seed=7, runner=runner,
                        chunk=20)
    c = monte_carlo(params, dists, [16.0, 22.0], samples=60, seed=8)
    np.testing.assert_array_equal(a.ok, b.ok)
    np.testing.assert_array_equal(a.t_k, b.t_k)
    assert not np.array_equal(a.samples["friction.Fc"], c.samples["friction.Fc"])
    # inside the ±20 % box every corner passed at 22 N: so does every sample
    assert a.probability[1] == 1.0
    assert a.probability[0] < 0.6
    lo, hi = a.band
    assert np.all(lo <= a.probability) and np.all(a.probability <= hi)


def test_monte_carlo_on_dask_gives_the_same_numbers(params, tmp_path):
    distributed = pytest.importorskip("distributed")
    f = tmp_path / "d.toml"
    f.write_text(UNIFORM_20)
    dists, _ = load_distributions(f, params)
    local = monte_carlo(params, dists, [20.0], samples=20, seed=1, chunk=10)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            make_runner(scheduler=cluster.scheduler_address) as runner:
        remote = monte_carlo(params, dists, [20.0], samples=20, seed=1, chunk=10,
                             runner=runner)
    np.testing.assert_array_equal(local.ok, remote.ok)
    np.testing.assert_array_equal(local.t_k, remote.t_k)


@pytest.mark.parametrize("text, fragment", [
    ("[friction.Fx]\ndist = 'normal'\nstd = 1\n", "friction.Fx"),
    ("[friction.Fc]\ndist = 'gamma'\n", "dist"),
    ("[friction.Fc]\ndist = 'normal'\nstd = -1\n", "std"),
    ("[friction.Fc]\ndist = 'uniform'\nlow = 5\nhigh = 4\n", "low < high"),
    ("[friction.Fc]\ndist = 'normal'\nstd = nan\n", "finite"),
    ("[friction.Fc]\ndist = 'normal'\nstdd = 1\n", "stdd"),
    ("this is not toml", "TOML"),
    ("seed = 1\n", "no distributions"),
])
def test_bad_distribution_files(params, tmp_path, capsys, text, fragment):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(emva.DataFileError, match=fragment):
        load_distributions(f, params)
    code = main(["robustness", "montecarlo", str(f), "--samples", "2"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err


def test_tune_cli_json(capsys):
    code = main(["tune", "--imax", "18", "--kmin", "16", "--kmax", "26", "--dk", "1",
                 "--tol", "0.05", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    (i18,) = out["intervals"]
    assert set(i18) >= {"imax", "k_min", "k_max", "limited_by"}
    assert out["common"]["k_min"] == i18["k_min"]


def test_tune_plot_and_table(tmp_path, params):
    result = tune(params, (18.0,), k_range=(16.0, 26.0), dk=1.0, tol=0.05)
    result.plot(tmp_path / "t.png")
    result.to_csv(tmp_path / "t.csv")
    assert (tmp_path / "t.png").stat().st_size > 10_000
    assert (tmp_path / "t.csv").read_text().startswith("imax,k_min,k_max,limited_by")
