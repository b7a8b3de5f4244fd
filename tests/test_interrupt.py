"""Ctrl-C on long commands: one line, status 130, within seconds, no process
left behind; an interrupted Monte Carlo resumes without recomputing.

The commands run as subprocesses in their own session, and SIGINT goes either
to the whole process group (what a terminal's Ctrl-C does) or to the main
process alone (what ``timeout -s INT`` or ``kill -INT`` does).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import emva
from emva.robustness import load_distributions, monte_carlo

psutil = pytest.importorskip("psutil")

EMVA = [sys.executable, "-c", "import sys; from emva.cli import main; sys.exit(main())"]
DIST = """
seed = 11
[friction.Fc]
dist = "uniform"
rel = 0.2
[friction.Fs]
dist = "uniform"
rel = 0.2
"""


def _start(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(EMVA + args, cwd=cwd, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _wait_for(cond, proc: subprocess.Popen, limit: float = 120.0) -> None:
    t0 = time.monotonic()
    while not cond():
        assert proc.poll() is None, "the command ended before the interrupt"
        assert time.monotonic() - t0 < limit, "the command never reached the interrupt point"
        time.sleep(0.02)


def _interrupt(proc: subprocess.Popen, *, group: bool, twice: bool = False) -> str:
    """SIGINT; returns stderr. Checks: status 130 within 5 s, one line, no
    worker left."""
    workers = psutil.Process(proc.pid).children(recursive=True)
    send = (lambda: os.killpg(proc.pid, signal.SIGINT)) if group else \
        (lambda: proc.send_signal(signal.SIGINT))
    t0 = time.monotonic()
    send()
    if twice:
        for _ in range(3):
            time.sleep(0.05)
            try:
                send()
            except ProcessLookupError:
                break
    try:
        _, err = proc.communicate(timeout=5)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail("the command did not exit within 5 s of SIGINT")
    elapsed = time.monotonic() - t0
    text = err.decode()
    assert proc.returncode == 130, text
    assert elapsed < 5.0
    assert text.rstrip().splitlines()[-1] == "emva: interrupted"
    assert "Traceback" not in text and "Exception ignored" not in text, text
    deadline = time.monotonic() + 3.0
    while True:
        alive = [w for w in workers if w.is_running() and w.status() != psutil.STATUS_ZOMBIE]
        if not alive or time.monotonic() > deadline:
            break
        time.sleep(0.05)
    assert not alive, f"workers left: {[w.pid for w in alive]}"
    return text


@pytest.mark.parametrize("moment, group, twice", [
    ("warm-up", True, False),       # while the workers compile the simulators
    ("sections", True, True),       # mid-sections, Ctrl-C pressed repeatedly
    ("sections", False, False),     # SIGINT to the main process only
])
def test_report_interrupted(tmp_path, moment, group, twice):
    out = tmp_path / "S"
    proc = _start(["report", "--quick", "--out", str(out), "--workers", "2"], tmp_path)
    if moment == "warm-up":
        _wait_for(lambda: (out / "figures").is_dir() and
                  len(psutil.Process(proc.pid).children()) >= 2, proc)
    else:
        _wait_for(lambda: any((out / "figures").glob("*.png")), proc)
    _interrupt(proc, group=group, twice=twice)


def test_long_keyon_list_interrupted(tmp_path):
    # 800 gains (the command takes at most 1,000): seconds of work, so the run cannot
    # end before the interrupt
    gains = [f"{k:g}" for k in np.arange(14.0, 30.0, 0.02)]
    proc = _start(["keyon", "--K", *gains, "--workers", "2", "--json"], tmp_path)
    _wait_for(lambda: len(psutil.Process(proc.pid).children()) >= 2, proc)
    time.sleep(0.5)
    _interrupt(proc, group=True)


def test_monte_carlo_interrupted_then_resumed_gives_the_same_numbers(tmp_path):
    (tmp_path / "d.toml").write_text(DIST)
    store = tmp_path / "mc.parquet"
    parts = tmp_path / "mc.parquet.partial"
    # long enough (about 8,000 key-ons) that the interrupt lands mid-run on any machine:
    # with 160 samples the whole run once finished before the interrupt arrived
    n, chunk = 4000, 20
    args = ["robustness", "montecarlo", "d.toml", "--K", "20", "23", "--samples", str(n),
            "--chunk", str(chunk), "--out", str(store), "--json"]
    proc = _start(args + ["--workers", "2"], tmp_path)
    _wait_for(lambda: len(list(parts.glob("samples-*.parquet"))) >= 6, proc)
    _interrupt(proc, group=True)
    finished = len(list(parts.glob("samples-*.parquet")))
    assert 6 <= finished < n // chunk and not store.exists()

    resumed = subprocess.run(EMVA + args + ["--workers", "2", "--quiet"], cwd=tmp_path,
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert resumed.stderr == ""
    got = json.loads(resumed.stdout)
    assert got["resumed"] == chunk * finished and got["computed"] == n - chunk * finished
    assert store.exists() and not parts.exists()

    params = emva.load_params()
    dists, _ = load_distributions(tmp_path / "d.toml", params)
    whole = monte_carlo(params, dists, [20.0, 23.0], samples=n, seed=11, chunk=chunk)
    assert [g["p"] for g in got["gains"]] == whole.probability.tolist()
    import pyarrow.parquet as pq

    table = pq.read_table(store).to_pydict()
    assert table["sample"] == np.repeat(np.arange(n), 2).tolist()
    np.testing.assert_array_equal(np.asarray(table["t_k"]), whole.t_k.ravel())
    np.testing.assert_array_equal(np.asarray(table["friction.Fc"]),
                                  np.repeat(whole.samples["friction.Fc"], 2))

    again = subprocess.run(EMVA + args + ["--workers", "1", "--quiet"], cwd=tmp_path,
                           capture_output=True, text=True, timeout=300)
    assert json.loads(again.stdout)["computed"] == 0  # a finished run is read back whole
