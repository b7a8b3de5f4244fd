"""`emva report`: the page renders in a browser, the cache, the paper table."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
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


def test_each_section_declares_every_parameter_section_it_reads(quick_report):
    # before: the validation section read magnet and target, the bifurcation
    # section control, undeclared: editing them left those sections cached
    out, _ = quick_report
    for s in SECTIONS:
        entry = json.loads((out / ".cache" / f"{s.name}.json").read_text())
        assert set(entry["reads"]) <= set(s.depends_on), (s.name, entry["reads"])
        assert entry["reads"], s.name


def _vouched(out: Path, names) -> dict[str, bytes]:
    """The published files the entries of ``names`` vouch for, by content."""
    files = {}
    for name in names:
        entry = json.loads((out / ".cache" / f"{name}.json").read_text())
        files.update({rel: (out / rel).read_bytes() for rel in entry["files"]})
    return files


def _page(out: Path) -> str:
    return re.sub(r"Generated by emva on [^;]*;", "", (out / "index.html").read_text())


def _start(args: list[str]) -> subprocess.Popen:
    # its own session: the interrupt goes to it and anything it started, as Ctrl-C would
    return subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _lock_owner(out: Path) -> str:
    try:
        return (out / ".lock").read_text()  # written once the lock is held
    except OSError:
        return ""


def _interrupt_after_first_staged(proc: subprocess.Popen, out: Path, *,
                                  group: bool = True) -> str:
    """Wait until ``proc`` has finished one section, send SIGINT; the section's name.

    To the process group as Ctrl-C does, or (``group=False``) to ``proc`` only.
    """
    staged = out / ".cache" / "staged"
    give_up = time.monotonic() + 900  # a guard against a hang, not a measured time
    while time.monotonic() < give_up and proc.poll() is None:
        done = [p.parent.name for p in staged.glob("*/entry.json")
                if not p.parent.name.startswith(".")] if staged.is_dir() else []
        if done:
            (os.killpg if group else os.kill)(proc.pid, signal.SIGINT)
            _, err = proc.communicate(timeout=600)
            assert proc.returncode == 130, err
            assert err.strip().splitlines()[-1] == "emva: interrupted"
            return done[0]
        time.sleep(0.05)
    proc.kill()
    pytest.fail(f"no section finished; exit status {proc.poll()}: {proc.stderr.read()}")


def _report_script(out: Path, overrides: dict, workers: int, sections: list[str]) -> list[str]:
    """A report run in a subprocess: the command line's status and last line on Ctrl-C."""
    return [sys.executable, "-c", (
        "import sys, emva\nfrom emva.report import build_report\n"
        "from emva.runner import make_runner\n"
        f"params = emva.load_params()\nparams = params.replace({overrides!r}) if "
        f"{bool(overrides)} else params\n"
        "try:\n"
        f"    with make_runner({workers}) as runner:\n"
        f"        build_report(params, {str(out)!r}, quick=True, runner=runner, "
        f"sections={sections!r})\n"
        "except KeyboardInterrupt:\n"
        "    print('emva: interrupted', file=sys.stderr)\n    sys.exit(130)\n")]


def test_an_interrupted_report_of_other_parameters_publishes_none_of_their_files(
        quick_report, tmp_path, capsys):
    # before: the preset report run again after an interrupted Fc = 4.4 run
    # reused six sections and published seven figures of the Fc = 4.4 valve: a
    # section still running in the pool at the interrupt wrote its figures, not
    # its cache entry, and the preset's entry then vouched for them
    clean, _ = quick_report
    out = tmp_path / "X"
    shutil.copytree(clean, out)
    # two sections in the pool (magnet is the preset's): the interrupt, to the
    # main process only, comes while keyon is still running in its worker
    proc = _start(_report_script(out, {"friction.Fc": 4.4}, 2, ["model", "magnet", "keyon"]))
    # a second writer meanwhile is refused, in one line
    while proc.poll() is None and not _lock_owner(out):
        time.sleep(0.05)
    code = main(["report", "--quick", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "another emva report" in err and len(err.splitlines()) == 1
    _interrupt_after_first_staged(proc, out, group=False)
    names = [s.name for s in SECTIONS]
    assert _vouched(out, names) == _vouched(clean, names)
    again = build_report(emva.load_params(), out, quick=True, progress=None)
    assert again.computed == []
    assert _vouched(out, names) == _vouched(clean, names)
    assert _page(out) == _page(clean)


def test_an_interrupted_report_resumes_with_every_finished_section(quick_report, tmp_path):
    clean, _ = quick_report
    out = tmp_path / "Y"
    subset = ["model", "magnet", "keyon"]
    finished = _interrupt_after_first_staged(_start(_report_script(out, {}, 1, subset)), out)
    assert not (out / "index.html").exists()
    result = build_report(emva.load_params(), out, quick=True, progress=None,
                          sections=subset)
    assert finished in result.reused
    assert sorted(result.computed + result.reused) == sorted(subset)
    assert not list((out / ".cache" / "staged").iterdir())  # the half section is gone
    # the files of a clean run, byte for byte; the page apart from its date
    assert _vouched(out, subset) == _vouched(clean, subset)
    fresh = tmp_path / "fresh"
    build_report(emva.load_params(), fresh, quick=True, progress=None,
                 sections=subset)
    assert _page(out) == _page(fresh)
    assert (out / "tables" / "paper_comparison.csv").read_bytes() == (
        fresh / "tables" / "paper_comparison.csv").read_bytes()


def test_the_same_values_from_a_file_reuse_the_sections_and_name_their_source(tmp_path):
    # before: Table I's text named the source, which is not in the cache key, so
    # the preset's text was reused for a file with the same values
    preset = emva.load_params()
    build_report(preset, tmp_path, quick=True, progress=None, sections=["model"])
    path = tmp_path / "myvalve.toml"
    path.write_text(preset.to_toml())
    from_file = emva.load_params(path)
    result = build_report(from_file, tmp_path, quick=True, progress=None, sections=["model"])
    assert result.reused == ["model"]
    page = (tmp_path / "index.html").read_text()
    assert str(path) in page and "preset dibernardo2012" not in page
