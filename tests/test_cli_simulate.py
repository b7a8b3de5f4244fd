"""``emva simulate``: JSON output, CSV samples, PNG figure, bad options."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from _support import preset

import emva
from emva.cli import main as cli_main

KINDS = {"start", "turn", "stick", "slip", "impact", "rest_on_stop", "leave_stop", "saturate",
         "unsaturate", "kickoff_end"}


def run_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    assert cli_main(["simulate", "--json", *args]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    return json.loads(out)


def test_json_output_has_the_documented_keys(capsys: pytest.CaptureFixture[str]) -> None:
    doc = run_json(capsys, "--t-end", "0.1", "--K", "22")
    assert {"status", "final", "stats", "events"} <= set(doc)
    assert doc["status"] == "completed"
    assert set(doc["final"]) == {"t", "x", "v"} and doc["final"]["t"] == pytest.approx(0.1)
    assert {"steps", "events"} <= set(doc["stats"])
    events = doc["events"]
    assert doc["stats"]["events"] == len(events) > 10
    assert all(set(e) == {"t", "kind", "x", "v"} for e in events)
    assert {e["kind"] for e in events} <= KINDS
    assert events[0]["kind"] == "start" and events[0]["t"] == 0.0
    assert [e["t"] for e in events] == sorted(e["t"] for e in events)
    # the same run through the API
    traj = emva.simulate(preset(), emva.KeyOnLaw.from_params(preset()).with_gain(22.0),
                         t_end=0.1)
    assert doc["final"] == pytest.approx(traj.final)
    assert [e["kind"] for e in events] == traj.events.kind


def test_json_reports_impacts_and_rest(capsys: pytest.CaptureFixture[str]) -> None:
    doc = run_json(capsys, "--open-loop", "--x-init", "0.0066", "--set", "friction.Fs=20",
                   "--t-end", "0.2")
    kinds = [e["kind"] for e in doc["events"]]
    assert kinds[-1] == "stick" and doc["status"] == "rest"
    assert doc["final"]["v"] == 0.0
    doc = run_json(capsys, "--open-loop", "--x-init", "0.0004", "--v-init", "-1.0",
                   "--t-end", "0.01")
    impacts = [e for e in doc["events"] if e["kind"] == "impact"]
    assert impacts and impacts[0]["x"] == preset()["plant.x_min"] and impacts[0]["v"] < 0


def test_out_writes_the_samples_as_csv(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "run.csv"
    assert cli_main(["simulate", "--t-end", "0.05", "--samples", "501", "--out", str(path)]) == 0
    assert str(path) in capsys.readouterr().out
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "x", "v", "u"]
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (501, 4)
    np.testing.assert_allclose(data[:, 0], np.linspace(0.0, 0.05, 501))
    p = preset()
    assert np.all((data[:, 1] >= p["plant.x_min"]) & (data[:, 1] <= p["plant.x_max"]))
    assert data[0, 1] == p.x0 and data[0, 2] == 0.0
    assert np.all(np.isfinite(data))
    # the kick-off force (preset) is applied at t = 0
    assert data[0, 3] == pytest.approx(p["control.kickoff_force"])


def test_plot_writes_a_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import matplotlib.image as mpimg

    path = tmp_path / "trajectory.png"
    assert cli_main(["simulate", "--t-end", "0.12", "--plot", str(path)]) == 0
    assert str(path) in capsys.readouterr().out
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = mpimg.imread(path)
    assert image.shape[0] > 300 and image.shape[1] > 900  # three panels side by side
    assert image[..., :3].std() > 0.05  # not blank


@pytest.mark.parametrize(("args", "named"), [
    (["--x-init", "0.01"], "x_init"),
    (["--x-init", "nan"], "--x-init"),
    (["--K", "-3"], "--K"),
    (["--t-end", "abc"], "--t-end"),
    (["--plot", "fig.jpeg"], "--plot"),
    (["--out", "no/such/folder/run.csv"], "--out"),
    (["--set", "impact.r=2"], "impact.r"),
    (["--frobnicate"], "--frobnicate"),
])
def test_bad_simulate_options_give_one_line_and_status_2(
        args: list[str], named: str, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.chdir(tmp_path)
    try:
        code = cli_main(["simulate", "--t-end", "0.01", *args])
    except SystemExit as exc:  # argparse usage errors exit from inside
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and named in lines[0] and "Traceback" not in err
