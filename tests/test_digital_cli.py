"""``--digital`` on ``emva keyon`` and ``emva bifurcation``: ideal and bench side by side."""

from __future__ import annotations

import json

from emva.cli import main


def test_keyon_digital_prints_both_chains_in_one_table(capsys):
    assert main(["keyon", "--K", "22", "--digital", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["chain"] for r in rows] == ["ideal", "digital"]
    ideal, bench = rows
    assert set(ideal) - {"chain"} <= set(bench)  # same fields, the bench adds its own
    assert ideal["reached"] and bench["reached"] and bench["t_k"] <= 0.1
    assert bench["digital"]["eps"] > 0 and bench["digital"]["estimator_delay"]["phase_deg"] > 0
    assert main(["keyon", "--K", "22", "--digital"]) == 0
    text = capsys.readouterr().out
    assert "digital bench: Ts = 70 us" in text and "bench: x = " in text


def test_bifurcation_digital_reports_landmark_shifts(capsys, tmp_path):
    out = tmp_path / "points.csv"
    argv = ["bifurcation", "--kmin", "8", "--kmax", "26", "--dk", "6", "--transient", "0.1",
            "--samples", "6", "--workers", "1", "--digital", "--out", str(out), "--json",
            "--plot", str(tmp_path / "fig7.png")]
    assert main(argv) == 0
    rows = json.loads(capsys.readouterr().out)
    shifts = {r["name"]: r for r in rows[0]["digital"]["shifts"]}
    assert set(shifts) == {"fold", "hopf", "grazing", "target_entry"}
    assert shifts["grazing"]["digital"] >= shifts["grazing"]["ideal"]
    assert (tmp_path / "points-digital-18A.csv").exists()
    # Fig. 15: the bench diagram over the ideal one, beside the ideal figure
    assert (tmp_path / "fig7-digital-18A.png").stat().st_size > 10_000
