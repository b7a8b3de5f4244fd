"""Identification round trips, statistics and result objects."""

from __future__ import annotations

import json

import numpy as np
import pytest

from emva import EmvaInputError, load_params
from emva.cli import main
from emva.identification import (
    FitOptions,
    GAOptions,
    LaserSensor,
    OnsetExperiment,
    identify,
    synth_free,
    synth_onset,
)
from emva.identification.uncertainty import linearised
from emva.runner import LocalRunner

SMALL_GA = GAOptions(population=16, generations=8, parents=6)
FRICTION = ("Fc", "Fs", "vs", "b")


@pytest.fixture(scope="module")
def preset():
    return load_params()


@pytest.fixture(scope="module")
def truth(preset):
    """Each fitted parameter 30 % away from the preset (Fc and vs down, Fs and b up)."""
    f = {"Fc": 0.7, "Fs": 1.3, "vs": 0.7, "b": 1.3}
    return preset.replace({f"friction.{k}": preset[f"friction.{k}"] * v for k, v in f.items()})


@pytest.fixture(scope="module")
def free_record(truth):
    return synth_free(truth, sensor=LaserSensor(rate=50_000, noise_std=5e-6), seed=11)


@pytest.fixture(scope="module")
def onset_record(truth):
    return synth_onset(truth, np.arange(10.0, 21.01, 0.5), t_end=0.008, seed=12)


@pytest.fixture(scope="module")
def free_fit(free_record, preset):
    return identify(free_record, preset, FRICTION,
                    options=FitOptions(ga=SMALL_GA, profile_points=5), seed=1)


def _err(result, truth, name):
    return result[name].value / truth[f"friction.{name}"] - 1


def test_round_trip_fc_and_b_within_5_percent(free_fit, truth):
    assert abs(_err(free_fit, truth, "Fc")) < 0.05
    assert abs(_err(free_fit, truth, "b")) < 0.05
    assert free_fit["Fc"].determined and free_fit["b"].determined
    # the residual is the sensor noise: the fit reached the noise floor
    assert free_fit.noise_std == pytest.approx(5e-6, rel=0.05)


def test_round_trip_flags_fs_and_vs_with_covering_errors(free_fit, truth):
    for name in ("Fs", "vs"):
        f = free_fit[name]
        true = truth[f"friction.{name}"]
        assert not f.determined
        assert any(w.startswith(f"{name} = ") and "poorly determined" in w
                   for w in free_fit.warnings)
        assert f.rel_stderr > 0.1
        assert abs(f.value - true) <= 2 * f.stderr
        assert f.interval[0] <= true <= f.interval[1]
    assert any("Fs and vs are strongly correlated" in w for w in free_fit.warnings)
    fs_profile = next(p for p in free_fit.profiles if p.name == "friction.Fs")
    fc_profile = next(p for p in free_fit.profiles if p.name == "friction.Fc")
    assert fc_profile.bounded
    assert fs_profile.J.max() - fs_profile.J_min < fc_profile.J.max() - fc_profile.J_min


def test_onset_data_bring_fs_within_5_percent(free_record, onset_record, preset, truth):
    res = identify(free_record, preset, FRICTION, onset=onset_record,
                   options=FitOptions(ga=SMALL_GA, profile_points=0), seed=1)
    assert abs(_err(res, truth, "Fs")) < 0.05
    assert res["Fs"].determined
    assert abs(_err(res, truth, "Fc")) < 0.05 and abs(_err(res, truth, "b")) < 0.05
    lo, hi = res.onset_bracket
    # gains 0.5 N apart, each widened by 3 standard errors of its rest position
    assert lo < truth["friction.Fs"] < hi and hi - lo < 1.0
    assert res.model_runs > 1000 and res.stages[0].name == "free response alone"


def test_noise_free_preset_data_return_the_preset(preset):
    rec = synth_free(preset, sensor=LaserSensor(noise_std=0.0, resolution=0.0))
    res = identify(rec, preset, FRICTION, options=FitOptions(ga=SMALL_GA, profile_points=0))
    for name in FRICTION:
        assert res[name].value == pytest.approx(preset[f"friction.{name}"], rel=1e-9)
    assert res.J == 0.0
    # a perfect fit is no evidence for Fs: the noise floor keeps it flagged
    assert not res["Fs"].determined and res["Fc"].determined


def test_parallel_and_serial_runs_agree(free_record, preset):
    opts = FitOptions(ga=GAOptions(population=8, generations=3, parents=4), profile_points=0)
    with LocalRunner(2) as runner:
        a = identify(free_record, preset, ("Fc", "b"), options=opts, seed=5, runner=runner)
    b = identify(free_record, preset, ("Fc", "b"), options=opts, seed=5)
    assert a["Fc"].value == b["Fc"].value and a["b"].value == b["b"].value
    assert a.model_runs == b.model_runs


def test_onset_bracket_from_outcomes(onset_record, truth):
    exp = OnsetExperiment(onset_record)
    moved = exp.started()
    gains = onset_record.gains
    threshold = truth["friction.Fs"] - truth["plant.k"] * 10e-6
    assert np.array_equal(moved, gains > threshold)


def test_linearised_matches_linear_least_squares():
    rng = np.random.default_rng(0)
    G = rng.normal(size=(200, 3))
    s2 = 0.04
    lin = linearised(G, s2, np.ones(3))
    cov = s2 * np.linalg.inv(G.T @ G)
    assert np.allclose(lin.cov_z, cov)
    assert np.allclose(lin.stderr, np.sqrt(np.diag(cov)))
    d = np.sqrt(np.diag(cov))
    assert np.allclose(lin.correlation, cov / np.outer(d, d))
    G[:, 2] = 0.0  # a parameter the data do not see
    lin = linearised(G, s2, np.ones(3))
    assert np.isinf(lin.stderr[2]) and np.all(np.isfinite(lin.stderr[:2]))


def test_result_exports(free_fit, tmp_path, preset):
    path = tmp_path / "fitted.toml"
    free_fit.write_toml(path)
    back = load_params(path)
    for name, f in free_fit.fitted.items():
        assert back[f"friction.{name}"] == pytest.approx(f.value, rel=1e-12)
    assert back["plant.m"] == preset["plant.m"]
    assert "emva identify" in back["meta.provenance"]
    d = json.loads(json.dumps(free_fit.to_dict(), allow_nan=True))
    assert set(d["fitted"]["Fc"]) >= {"value", "stderr", "interval95", "determined"}
    assert d["correlation"]["Fc"]["Fc"] == 1.0
    table = free_fit.table()
    assert table.count("\n") == 4 and "NO" in table
    free_fit.to_csv(tmp_path / "fit.csv")
    rows = (tmp_path / "fit.csv").read_text().splitlines()
    assert rows[0].startswith("name,value,stderr") and rows[1].startswith("friction.Fc,")
    fig = free_fit.plot(tmp_path / "fig2.png")
    assert (tmp_path / "fig2.png").stat().st_size > 10_000 and len(fig.axes) == 2
    free_fit.plot_profiles(tmp_path / "profiles.png")
    assert (tmp_path / "profiles.png").exists()


def test_bad_fit_names(free_record, preset):
    with pytest.raises(EmvaInputError, match="--fit Fx: unknown parameter"):
        identify(free_record, preset, ("Fx",))
    with pytest.raises(EmvaInputError, match="given twice"):
        identify(free_record, preset, ("Fc", "friction.Fc"))
    with pytest.raises(EmvaInputError, match="give a free-response record"):
        identify(None, preset)


def test_cli_identify_json_and_outputs(tmp_path, capsys, free_record):
    data = tmp_path / "free.csv"
    free_record.to_csv(data)
    out, fig = tmp_path / "fit.toml", tmp_path / "fig.png"
    code = main(["identify", str(data), "--fit", "Fc,b", "--population", "8",
                 "--generations", "3", "--profile-points", "0", "--out", str(out),
                 "--plot", str(fig), "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) >= {"fitted", "J", "model_runs", "warnings"}
    assert set(d["fitted"]) == {"Fc", "b"} and d["fitted"]["b"]["stderr"] > 0
    assert load_params(out)["friction.b"] == pytest.approx(d["fitted"]["b"]["value"])
    assert fig.stat().st_size > 10_000
    code = main(["identify", str(data), "--fit", "Fc", "--no-ga", "--profile-points", "0"])
    text = capsys.readouterr().out
    assert code == 0 and "model runs" in text and text.startswith("param")
    assert main(["identify", str(data), "--out", str(tmp_path / "x.txt")]) == 2
    assert "--out" in capsys.readouterr().err
