"""Start-up: the package and the light commands load without the compiler.

Each check runs in a fresh interpreter and reads its ``sys.modules``:
``import emva`` loads no kernel (nothing is compiled or read from Numba's
cache before a simulation is asked for), ``emva --help`` and ``emva params
show`` load neither Numba nor SciPy, and the first simulation does load the
kernel (so the check could fail).
"""

from __future__ import annotations

import json
import subprocess
import sys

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
