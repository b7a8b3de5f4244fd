"""Sensitivity index (6), ranking, Figs. 3-4 and Sobol indices."""

from __future__ import annotations

import json

import numpy as np
import pytest

from emva import EmvaInputError, load_params
from emva.cli import main
from emva.sensitivity import (
    all_together,
    free_response,
    one_at_a_time,
    oscillation_time,
    sensitivity_index,
    sobol,
)


@pytest.fixture(scope="module")
def preset():
    return load_params()


@pytest.fixture(scope="module")
def oat(preset):
    return one_at_a_time(preset, range_=0.2, steps=9)


def test_index_is_zero_at_nominal(preset, oat):
    nominal = free_response(preset)
    assert sensitivity_index(nominal, free_response(preset)) == 0.0
    k = int(np.flatnonzero(oat.deltas == 0)[0])
    assert all(oat.index[n][k] == 0.0 for n in oat.names)


def test_index_grows_with_the_perturbation(oat):
    k = len(oat.deltas) // 2
    for name in oat.names:
        v = oat.index[name]
        assert np.all(np.diff(v[k:]) > 0), name  # 0 .. +20 %
        assert np.all(np.diff(v[: k + 1]) < 0), name  # -20 % .. 0


def test_ranking_is_stable_under_a_finer_grid(preset, oat):
    finer = one_at_a_time(preset, range_=0.2, steps=17)
    assert finer.ranking == oat.ranking
    assert oat.ranking[:2] == ["plant.m", "plant.k"] or oat.ranking[:2] == ["plant.k", "plant.m"]
    assert oat.ranking[-2:] == ["friction.Fs", "friction.vs"]
    assert np.allclose(finer.index["friction.b"][::2], oat.index["friction.b"])


def test_horizon_is_the_free_oscillation(preset, oat):
    t_rest = oscillation_time(preset)
    assert 0.05 < t_rest < 0.07
    assert oat.settings["t_end"] == pytest.approx(t_rest, abs=1e-4)
    assert oat.nominal.status in ("completed", "rest")


def test_all_friction_parameters_together(preset, oat):
    tog = all_together(preset, range_=0.2)
    assert tog.index.shape == (2,) and np.all(tog.index > 0)
    assert len(tog.responses) == 3
    # together they move the response more than any one of them alone
    friction_alone = max(float(oat.index[n].max()) for n in oat.names if "friction" in n)
    assert tog.index.max() > friction_alone


def test_sobol_indices_rank_like_one_at_a_time(preset):
    s = sobol(preset, ("plant.m", "friction.Fc", "friction.Fs"), range_=0.2, n_base=16)
    assert s.model_runs == 16 * (3 + 2) + 1
    assert s.ST[0] > s.ST[1] > s.ST[2] >= 0
    assert set(s.to_dict()) >= {"m", "Fc", "Fs"}


def test_bad_arguments(preset):
    with pytest.raises(EmvaInputError, match="steps = 4"):
        one_at_a_time(preset, steps=4)
    with pytest.raises(EmvaInputError, match="range_ = 1.5"):
        one_at_a_time(preset, range_=1.5)
    with pytest.raises(EmvaInputError, match="power of two"):
        sobol(preset, n_base=10)


def test_cli_sensitivity(tmp_path, capsys):
    fig, table = tmp_path / "fig34.png", tmp_path / "index.csv"
    code = main(["sensitivity", "--range", "0.1", "--steps", "5", "--plot", str(fig),
                 "--out", str(table), "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert d["ranking"][-1] == "vs" and len(d["deltas"]) == 5
    assert d["index_percent"]["Fc"][2] == 0.0
    assert set(d["together"]) >= {"names", "index_percent"}
    assert fig.stat().st_size > 10_000
    assert table.read_text().splitlines()[0] == "delta,m,k,Fc,Fs,vs,b"
    assert main(["sensitivity", "--steps", "4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--steps: 4: expected an odd whole number" in err
    code = main(["sensitivity", "--names", "Fc,b", "--together", "Fc", "--steps", "3"])
    out = capsys.readouterr().out
    assert code == 0 and "ranking: b > Fc" in out
