"""Start-up: the package and the light commands load without the compiler.

Each check runs in a fresh interpreter and reads its ``sys.modules``:
``import emva`` loads no kernel (nothing is compiled or read from Numba's
cache before a simulation is asked for), ``emva --help`` and ``emva params
show`` load neither Numba nor SciPy, and the first simulation does load the
kernel (so the check could fail). A Ctrl-C at any moment of the command's
loading ends in one line and status 130, never a traceback.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

HEAVY = ("numba", "scipy", "emva._kernel", "emva._core", "emva.digital._kernel")


def modules_after(code: str) -> set[str]:
    """The modules loaded after running ``code`` in a fresh interpreter."""
    probe = (f"{code}\nimport json, sys\n"
             "sys.stderr.write('\\nMODULES' + json.dumps(sorted(sys.modules)))\n")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=300, check=False)
    tail = done.stderr.rsplit("MODULES", 1)
    assert len(tail) == 2, done.stderr
    return set(json.loads(tail[1]))


def command(*argv: str) -> str:
    """Code that runs the command line with ``argv`` and swallows its exit."""
    return ("import sys\nfrom emva.cli import main\n"
            f"sys.argv = ['emva', *{list(argv)!r}]\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n")


def test_import_emva_loads_no_kernel() -> None:
    loaded = modules_after("import emva\nemva.KeyOnLaw, emva.Params, emva.TargetRegion")
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))


@pytest.mark.parametrize("argv", [("--help",), ("params", "show")])
def test_light_commands_load_neither_numba_nor_scipy(argv: tuple[str, ...]) -> None:
    loaded = modules_after(command(*argv))
    assert "emva.cli" in loaded
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))


def test_a_simulation_loads_the_kernel() -> None:
    loaded = modules_after(
        "import emva\np = emva.load_params(preset='dibernardo2012')\n"
        "emva.simulate(p, emva.OPEN_LOOP, t_end=1e-3)")
    assert {"numba", "emva._kernel", "emva._core"} <= loaded
    assert json.dumps(sorted(loaded))  # the probe itself worked


# -- Ctrl-C while the command loads ------------------------------------------------


def _console_command() -> list[str]:
    script = Path(sys.executable).with_name("emva")  # the console script pip installed
    if script.exists():
        return [str(script)]
    return [sys.executable, "-c", "import sys; from _emva_entry import main; sys.exit(main())"]


@pytest.mark.parametrize("delay", [0.0, 0.05, 0.1, 0.2, 0.4])
def test_ctrl_c_while_the_command_loads_is_one_line_and_status_130(delay: float) -> None:
    # The delay counts from the moment the entry module has been imported (the first
    # line of the command: what runs before it is Python's own start-up), read from
    # Python's import-time log on stderr; the command then still loads NumPy, SciPy
    # and Numba's cache for a second or more.
    env = dict(os.environ, PYTHONPROFILEIMPORTTIME="1")
    # --quiet: on a loaded machine the command may already be running at the last delay,
    # and its progress line is not what is checked here
    proc = subprocess.Popen([*_console_command(), "keyon", "--K", "22", "--digital",
                             "--workers", "1", "--quiet"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    lines: list[str] = []
    loaded = threading.Event()

    def drain() -> None:  # keep reading, so that the child never blocks on a full pipe
        for line in proc.stderr:
            lines.append(line)
            if line.rstrip().endswith("| _emva_entry"):
                loaded.set()
        loaded.set()

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    try:
        assert loaded.wait(120) and proc.poll() is None, "".join(lines)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    reader.join(10)
    said = [ln.rstrip() for ln in lines if not ln.startswith("import time:")]
    assert "Traceback" not in "".join(lines), "".join(said)
    assert proc.returncode == 130, said
    assert said == ["emva: interrupted"]


def test_python_m_emva_is_the_command() -> None:
    done = subprocess.run([sys.executable, "-m", "emva", "params", "list"],
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert "dibernardo2012" in done.stdout.split()
