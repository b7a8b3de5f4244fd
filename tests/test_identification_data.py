"""Data files: loading, validation, one clear error line, no overwrite on failure."""

from __future__ import annotations

import numpy as np
import pytest

from emva import DataFileError, load_params
from emva.cli import main
from emva.identification import LaserSensor, load_free, load_onset, synth_free, synth_onset


@pytest.fixture(scope="module")
def preset():
    return load_params()


@pytest.fixture(scope="module")
def free_csv(tmp_path_factory, preset):
    path = tmp_path_factory.mktemp("data") / "free.csv"
    synth_free(preset, seed=3).to_csv(path)
    return path


def _write(path, header, rows):
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return path


def _good_rows(n=40):
    t = np.arange(n) * 2e-5
    return [(ti, 3.5e-3 + 1e-4 * np.sin(800 * ti)) for ti in t]


def test_free_record_round_trip(free_csv, preset):
    rec = load_free(free_csv)
    assert rec.v is None
    assert rec.rate == pytest.approx(50_000, rel=1e-9)
    assert np.count_nonzero(rec.t < 0) == 100  # 2 ms held closed before the release
    assert rec.x_release == pytest.approx(preset["plant.x_min"], abs=1.5e-6)
    assert rec.t[rec.fit_mask][0] == 0.0


def test_onset_record_round_trip(tmp_path, preset):
    rec = synth_onset(preset, [13.0, 14.0, 15.0], t_end=4e-3, seed=1)
    path = tmp_path / "onset.csv"
    rec.to_csv(path)
    back = load_onset(path)
    assert back.gains.tolist() == [13.0, 14.0, 15.0]
    run = back.runs[0]
    assert run.x_rest == pytest.approx(preset.x0 + 10e-6, abs=2e-6)
    assert np.allclose(run.x, rec.runs[0].x)


def test_sensor_quantises_and_clips():
    s = LaserSensor(noise_std=0.0, resolution=1e-6)
    y = s.measure(np.array([1.2e-6, -1e-3, 20e-3]), np.random.default_rng(0))
    assert y.tolist() == [1e-6, 0.0, 10e-3]


BAD = {
    "mm": ("t,x", [(i * 2e-5, 3.5 + 0.1 * i) for i in range(40)], "millimetres"),
    "nan": ("t,x", _good_rows()[:17] + [(17 * 2e-5, "nan")] + _good_rows()[18:],
            "line 19: x = nan is not a finite number"),
    "one_row": ("t,x", _good_rows(1), "1 data row(s); at least 20"),
    "unsorted": ("t,x", _good_rows()[:10] + [_good_rows()[11], _good_rows()[10]]
                 + _good_rows()[12:], "line 13: time does not increase"),
    "missing_column": ("t,y", _good_rows(), "missing column 'x'"),
    "text": ("t,x", _good_rows()[:5] + [(1e-4, "abc")] + _good_rows()[6:],
             "x = 'abc' is not a number"),
    "no_header": ("0,0.0035", _good_rows(), "not a header"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_data_file_one_clear_line(tmp_path, capsys, case):
    header, rows, expected = BAD[case]
    path = _write(tmp_path / f"{case}.csv", header, rows)
    with pytest.raises(DataFileError, match=expected.replace("(", r"\(").replace(")", r"\)")):
        load_free(path)
    out = tmp_path / "fitted.toml"
    out.write_text("# precious\n")
    code = main(["identify", str(path), "--out", str(out), "--no-ga", "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("emva: error: ")
    assert str(path) in err and expected.split(":")[0] in err
    assert out.read_text() == "# precious\n"  # never overwritten on failure


def test_bad_onset_files(tmp_path):
    rows = [(13.0, i * 2e-5, 3.51e-3) for i in range(30)] + \
        [(14.0, i * 2e-5, 3.51e-3) for i in range(30)] + \
        [(13.0, i * 2e-5, 3.51e-3) for i in range(30)]
    with pytest.raises(DataFileError, match="second block of rows with K = 13"):
        load_onset(_write(tmp_path / "split.csv", "K,t,x", rows))
    with pytest.raises(DataFileError, match="missing column 'k'"):
        load_onset(_write(tmp_path / "nok.csv", "t,x", _good_rows()))
    with pytest.raises(DataFileError, match="run K = 14 N has 5 row"):
        load_onset(_write(tmp_path / "short.csv", "K,t,x", rows[:30] + rows[30:35]))


def test_positions_outside_the_stroke_are_refused(tmp_path, preset):
    from emva.identification import identify

    rows = [(i * 2e-5, 9e-3) for i in range(40)]
    rec = load_free(_write(tmp_path / "far.csv", "t,x", rows))
    with pytest.raises(DataFileError, match="outside the stroke"):
        identify(rec, preset)


def test_synth_cli_writes_both_kinds(tmp_path, capsys):
    free, onset = tmp_path / "f.csv", tmp_path / "o.csv"
    assert main(["synth", "--out", str(free), "--t-end", "0.01", "--seed", "2"]) == 0
    assert main(["synth", "--kind", "onset", "--gains", "12:15:1", "--t-end", "0.003",
                 "--out", str(onset), "--json"]) == 0
    assert load_free(free).t[-1] == pytest.approx(0.01)
    rec = load_onset(onset)
    assert rec.gains.tolist() == [12.0, 13.0, 14.0, 15.0]
    # threshold K = Fs - k * offset = 13.9 - 1e5 * 1e-5 = 12.9 N
    assert '"first_gain_that_starts": 13.0' in capsys.readouterr().out
    assert main(["synth", "--kind", "onset", "--offset", "0", "--out", str(onset)]) == 2
    assert "offset" in capsys.readouterr().err
