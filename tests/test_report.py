"""`emva report`: the page renders in a browser, the cache, the paper table."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

import emva
from emva.cli import main
from emva.report import build_report
from emva.report.sections import SECTIONS

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory) -> tuple[Path, object]:
    out = tmp_path_factory.mktemp("report")
    result = build_report(emva.load_params(), out, quick=True, progress=None)
    return out, result


def _chromium(*args: str, tmp: Path) -> subprocess.CompletedProcess:
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp / 'chromium-profile'}", "--virtual-time-budget=15000"]
    return subprocess.run([CHROMIUM, *flags, *args], capture_output=True, text=True,
                          timeout=180, check=False)


def test_every_section_and_table_is_on_the_page(quick_report):
    out, result = quick_report
    page = (out / "index.html").read_text()
    for s in SECTIONS:
        assert f"id='{s.name}'" in page
    tables = re.findall(r'<table id="table-([\w.-]+)"', page)
    assert "paper_comparison" in tables and "table4_tuning" in tables
    for name in tables:
        assert (out / "tables" / f"{name}.csv").exists()
    for img in re.findall(r"src='figures/([\w.-]+)\.png'", page):
        assert (out / "figures" / f"{img}.png").stat().st_size > 5000
        assert (out / "figures" / f"{img}.svg").exists()
    assert "http://" not in page and "https://" not in page  # self-contained


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed "
                    "(.ci/run installs it)")
def test_page_renders_in_headless_chromium(quick_report, tmp_path):
    out, _ = quick_report
    url = (out / "index.html").resolve().as_uri()
    dom = _chromium("--dump-dom", url, tmp=tmp_path)
    match = re.search(r'data-figures="(\d+)/(\d+)"', dom.stdout)
    assert match, dom.stderr[-2000:]
    loaded, total = map(int, match.groups())
    assert total >= 5 and loaded == total
    assert dom.stdout.count("<table") >= 5
    shot = tmp_path / "report.png"
    _chromium(f"--screenshot={shot}", "--window-size=1280,3000", url, tmp=tmp_path)
    assert shot.stat().st_size > 20_000


def test_model_determined_rows_pass(quick_report):
    _, result = quick_report
    table = result.comparison
    assert table.columns[-1] == "verdict"
    verdicts = {row[0]: row[-1] for row in table.rows}
    for label, verdict in verdicts.items():
        expected = "comparison" if "bench" in label else "pass"
        assert verdict == expected, (label, verdict)
    # the bench measurements are comparisons, not pass/fail
    assert verdicts["bench K = 22: whole opening (ms)"] == "comparison"


def test_editing_friction_recomputes_only_what_depends_on_it(tmp_path):
    params = emva.load_params()
    subset = ["model", "magnet", "keyon"]
    first = build_report(params, tmp_path, quick=True, progress=None, sections=subset)
    assert sorted(first.computed) == sorted(subset)
    again = build_report(params, tmp_path, quick=True, progress=None, sections=subset)
    assert again.computed == [] and sorted(again.reused) == sorted(subset)
    edited = build_report(params.replace({"friction.Fc": 4.2}), tmp_path, quick=True,
                          progress=None, sections=subset)
    assert sorted(edited.computed) == ["keyon", "model"]
    assert edited.reused == ["magnet"]


def test_a_users_valve_gets_no_paper_column(tmp_path):
    params = emva.load_params().replace({"friction.Fc": 4.2})
    result = build_report(params, tmp_path, quick=True, progress=None, sections=["model"])
    assert result.comparison.columns == ["quantity", "this valve"]


def test_bad_parameters_fail_before_any_work(tmp_path, capsys):
    out = tmp_path / "never"
    code = main(["report", "--quick", "--out", str(out), "--set", "friction.Fs=1"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "friction.Fs" in err
    assert not out.exists()
