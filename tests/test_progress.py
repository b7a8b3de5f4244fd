"""The progress reporter: counts from the runner, plain lines off a terminal,
silence when quiet, a live line on a terminal, never on stdout."""

from __future__ import annotations

import io
import json
import os
import re
import subprocess
import sys

import pytest

from emva.cli import main
from emva.progress import Progress
from emva.runner import Runner


class FakeRunner(Runner):
    """Finishes the tasks in reverse order, each 'taking' 0.5 s."""

    def _run(self, fn, items):
        for i in reversed(range(len(items))):
            yield i, 0.5, f"done {items[i]}"


def test_counts_and_plain_lines_from_a_fake_runner():
    stream = io.StringIO()
    progress = Progress(stream)
    assert not progress.live  # a StringIO is not a terminal
    runner = FakeRunner(progress)
    out = runner.map(str, ["a", "b", "c"], stage="scan", parts=["x", "y", "x"])
    assert out == ["done a", "done b", "done c"]  # order kept
    seen = []
    for i, _ in runner.completed(str, range(4), stage="bisection"):
        seen.append(i)
    assert seen == [3, 2, 1, 0]
    lines = stream.getvalue().splitlines()
    assert lines[0] == "[scan] 3 tasks..."
    # tasks finish in reverse: the last "x" ends part x after y has ended
    assert re.fullmatch(r"\[scan\] y: done at \d+\.\d s", lines[1])
    assert re.fullmatch(r"\[scan\] x: done at \d+\.\d s", lines[2])
    assert re.fullmatch(r"\[scan\] 3/3 done in \d+\.\d s", lines[3])
    assert lines[4] == "[bisection] 4 tasks..."
    assert re.fullmatch(r"\[bisection\] 4/4 done in \d+\.\d s", lines[5])
    assert len(lines) == 6
    t = progress.timings
    assert set(t) == {"scan", "bisection", "x", "y"}
    assert t["x"] == pytest.approx(1.0) and t["y"] == pytest.approx(0.5)


def test_stage_counts_every_task():
    progress = Progress(io.StringIO(), quiet=True)
    with progress.stage("chunks", 5) as stage:
        for _ in range(5):
            stage.advance()
        assert stage.done == 5


def test_quiet_is_silent_but_still_times():
    stream = io.StringIO()
    progress = Progress(stream, quiet=True, live=True)
    FakeRunner(progress).map(str, range(3), stage="scan")
    progress.message("hello")
    assert stream.getvalue() == ""
    assert "scan" in progress.timings


def test_an_interrupted_stage_has_no_done_line():
    stream = io.StringIO()
    runner = FakeRunner(Progress(stream))
    with pytest.raises(KeyboardInterrupt):
        for _ in runner.completed(str, range(3), stage="sweeps"):
            raise KeyboardInterrupt
    assert stream.getvalue().splitlines() == ["[sweeps] 3 tasks..."]


def test_command_json_has_timings_and_stderr_has_the_stages(capsys):
    assert main(["keyon", "--K", "20", "22", "--no-catch", "--workers", "1", "--json"]) == 0
    cap = capsys.readouterr()
    rows = json.loads(cap.out)
    assert len(rows) == 2 and all("key-on" in r["timings"] for r in rows)
    assert "[key-on] 2 tasks..." in cap.err and "[key-on] 2/2 done" in cap.err
    assert main(["keyon", "--K", "20", "22", "--no-catch", "--workers", "1", "--json",
                 "--quiet"]) == 0
    cap = capsys.readouterr()
    assert cap.err == "" and json.loads(cap.out)


_LIVE = """
import sys, time
from emva.progress import Progress
from emva.runner import SerialRunner
def slow(x):
    time.sleep(0.3)
    return x
progress = Progress()
assert progress.live, "stderr should be a terminal"
SerialRunner(progress).map(slow, range(4), stage="return map")
print("result on stdout")
"""


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a pseudo-terminal")
def test_live_line_under_a_pseudo_terminal():
    master, slave = os.openpty()
    proc = subprocess.Popen([sys.executable, "-c", _LIVE], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # the terminal closed with the process
            break
        if not data:
            break
        chunks.append(data)
    out, _ = proc.communicate(timeout=30)
    os.close(master)
    assert proc.returncode == 0
    assert out.decode() == "result on stdout\n"  # stdout never carries progress
    text = b"".join(chunks).decode(errors="replace")
    assert "\r" in text  # one line, rewritten in place
    states = re.findall(r"return map:.*?(\d)/4", text)
    assert len(set(states)) >= 3 and states[-1] == "4"  # it updates, then ends complete
    assert re.search(r"\d\d:\d\d<\d\d:\d\d", text)  # elapsed < time left


def test_an_empty_batch_shows_no_stage():
    stream = io.StringIO()
    runner = FakeRunner(Progress(stream))
    assert runner.map(str, [], stage="bisection") == []
    assert stream.getvalue() == "" and runner.timings == {}


def test_a_live_line_starts_no_thread():
    import threading

    before = threading.active_count()
    with Progress(io.StringIO(), live=True).stage("x", 2) as stage:
        stage.advance()
        # a second thread would make the runner's pool start by forkserver
        assert threading.active_count() == before


def test_one_part_per_task_adds_no_lines():
    stream = io.StringIO()
    progress = Progress(stream)
    FakeRunner(progress).map(str, range(3), stage="sections", parts=["model", "tuning", "bench"])
    assert len(stream.getvalue().splitlines()) == 2  # start and end only
    assert set(progress.timings) == {"sections", "model", "tuning", "bench"}
