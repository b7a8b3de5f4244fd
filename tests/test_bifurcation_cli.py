"""``emva bifurcation`` and ``emva portrait``."""

from __future__ import annotations

import json

import pytest

from emva.bifurcation import PoincareTable
from emva.cli import main


def _json(capsys) -> object:
    return json.loads(capsys.readouterr().out)


def test_bifurcation_json_landmarks(capsys):
    assert main(["bifurcation", "--no-sweep", "--json", "--workers", "1"]) == 0
    out = _json(capsys)
    assert isinstance(out, list) and len(out) == 1
    d = out[0]
    assert d["imax"] == 18.0
    for key in ("fold", "hopf", "grazing", "target_entry"):
        lm = d["landmarks"][key]
        lo, hi = lm["interval"]
        assert lo <= lm["K"] <= hi and lm["method"]
    assert [r["name"] for r in d["regions"]] == ["I", "II", "III", "IV"]
    assert d["landmarks"]["hopf"]["K"] == pytest.approx(13.9, abs=0.05)


def test_bifurcation_sweep_writes_table_and_figure(tmp_path, capsys):
    out, fig, t3 = tmp_path / "points.parquet", tmp_path / "fig7.png", tmp_path / "t3.csv"
    code = main(["bifurcation", "--kmin", "12", "--kmax", "20", "--dk", "1",
                 "--transient", "0.05", "--samples", "8", "--workers", "2", "--out", str(out),
                 "--plot", str(fig), "--table-iii", str(t3)])
    assert code == 0
    text = capsys.readouterr().out
    assert "hopf" in text and "regions: I" in text
    table = PoincareTable.read(out)
    assert set(table.direction) == {"forward", "backward"} and len(table) > 0
    assert table.K.min() == 12.0 and table.K.max() == 20.0
    assert fig.stat().st_size > 20_000
    assert t3.read_text().startswith("imax,fold,")


@pytest.mark.parametrize("argv, message", [
    (["bifurcation", "--dk", "0", "--no-sweep"], "--dk"),
    (["bifurcation", "--out", "points.txt"], ".csv, .parquet"),
    (["bifurcation", "--kmin", "20", "--kmax", "10"], "--kmax"),
    (["bifurcation", "--no-sweep", "--out", "p.csv"], "--no-sweep"),
    (["portrait"], "--K"),
])
def test_bad_input_is_one_line_and_status_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_portrait_json_plot_and_curves(tmp_path, capsys):
    fig, csv_out = tmp_path / "portraits.png", tmp_path / "curves.csv"
    code = main(["portrait", "--K", "4.8", "14", "--t-end", "0.03", "--samples", "600",
                 "--workers", "2", "--json", "--plot", str(fig), "--out", str(csv_out)])
    assert code == 0
    out = _json(capsys)
    assert [p["K"] for p in out] == [4.8, 14.0]
    roles_48 = {o["role"] for o in out[0]["orbits"]}
    assert {"trajectory", "stable cycle", "separatrix"} <= roles_48
    assert out[0]["equilibrium_set"]["lo"] < 3.5e-3 < out[0]["equilibrium_set"]["hi"]
    assert [c["stability"] for c in out[1]["cycles"]] == ["stable"]
    assert fig.stat().st_size > 20_000
    assert csv_out.read_text().startswith("K,curve,role,x,v")
