"""The layers of the package, read from its import graph (ast over src/emva).

model -> simulator -> analysis -> presentation: a module imports only from its
own layer or the layers to its left. :data:`LAYERS` gives every module its
layer, by the longest matching name; a module it does not name fails the
test, except new top-level modules, which count as analysis (private
``_name`` modules as simulator) until placed here.

Two kinds of rightward edge are allowed, each for a stated reason:

* inside a function whose name starts with ``plot``, an import of
  ``emva.plotting``: the result objects' ``.plot()`` convenience draws
  through the presentation layer only when called;
* :data:`FORWARDS`: a package that keeps names that moved to another layer
  importable from the old place, on first use, by code written against it.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "emva"

MODEL, SIMULATOR, ANALYSIS, PRESENTATION = range(4)
NAMES = ("model", "simulator", "analysis", "presentation")

LAYERS: dict[str, int] = {
    # model: the valve, its parameters, force laws, control laws, targets
    "emva.errors": MODEL,
    "emva.params": MODEL,
    "emva.magnet": MODEL,
    "emva._forcemap": MODEL,
    "emva._curve": MODEL,
    "emva._files": MODEL,
    "emva.control": MODEL,
    "emva.target": MODEL,
    # simulator: the ideal loop and the virtual bench
    "emva._kernel": SIMULATOR,
    "emva.simulate": SIMULATOR,
    "emva.digital": SIMULATOR,
    # analysis: everything computed with the simulators
    "emva.keyon": ANALYSIS,
    "emva.tuning": ANALYSIS,
    "emva.robustness": ANALYSIS,
    "emva.sensitivity": ANALYSIS,
    "emva.bifurcation": ANALYSIS,
    "emva.identification": ANALYSIS,
    "emva.bench": ANALYSIS,
    "emva.runner": ANALYSIS,
    "emva.progress": ANALYSIS,
    "emva.store": ANALYSIS,
    "emva.strategies": ANALYSIS,
    # presentation: figures, the report, the command line, the public facade
    "emva.plotting": PRESENTATION,
    "emva.report": PRESENTATION,
    "emva.cli": PRESENTATION,
    "emva": PRESENTATION,  # the package itself re-exports every layer
}

# package -> where its moved names now live (imported lazily, in __getattr__)
FORWARDS = {"emva.digital": "emva.bench"}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer_of(module: str) -> int:
    best = max((name for name in LAYERS if module == name or module.startswith(name + ".")),
               key=len, default=None)
    if best is not None and (best != "emva" or module == "emva"):
        return LAYERS[best]
    top = module.split(".")[1]
    if module.count(".") == 1:  # a new top-level module
        return SIMULATOR if top.startswith("_") else ANALYSIS
    raise AssertionError(f"{module}: no layer in LAYERS; add its package")


def _resolve(node: ast.ImportFrom, module: str, is_package: bool) -> list[str]:
    if node.level == 0:
        base = node.module or ""
    else:
        pkg = module.split(".") if is_package else module.split(".")[:-1]
        pkg = pkg[:len(pkg) - (node.level - 1)]
        base = ".".join(pkg + ([node.module] if node.module else []))
    out = []
    for alias in node.names:  # ``from . import bench`` names a module
        if base == "emva" and alias.name.startswith("__"):
            continue  # the package's own metadata (``__version__``), loaded first anyway
        sub = f"{base}.{alias.name}"
        rel = Path(*sub.split("."))
        if (SRC.parent / rel).is_dir() or (SRC.parent / rel).with_suffix(".py").exists():
            out.append(sub)
        else:
            out.append(base)
    return out


def imports(module: str, source: str, is_package: bool = False):
    """(imported module, enclosing function name or None, line) for each emva import."""
    tree = ast.parse(source)
    found = []

    def visit(node, func):
        for child in ast.iter_child_nodes(node):
            if (isinstance(child, ast.If) and isinstance(child.test, ast.Name)
                    and child.test.id == "TYPE_CHECKING"):
                # names for annotations only: no dependency at run time (an
                # object of a higher layer passed in, as import-linter counts it)
                visit(ast.Module(body=child.orelse, type_ignores=[]), func)
                continue
            f = child.name if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef) else func
            if isinstance(child, ast.ImportFrom):
                for target in _resolve(child, module, is_package):
                    found.append((target, func, child.lineno))
            elif isinstance(child, ast.Import):
                found.extend((a.name, func, child.lineno) for a in child.names)
            visit(child, f)

    visit(tree, None)
    return [(t, f, n) for t, f, n in found if t == "emva" or t.startswith("emva.")]


def violations(module: str, source: str, is_package: bool = False) -> list[str]:
    mine = layer_of(module)
    wrong = []
    for target, func, line in imports(module, source, is_package):
        theirs = layer_of(target)
        if theirs <= mine:
            continue
        if func is not None and func.startswith("plot") and target.startswith("emva.plotting"):
            continue
        if func == "__getattr__" and FORWARDS.get(module) == target:
            continue
        wrong.append(f"line {line}: {NAMES[mine]} {module} imports {NAMES[theirs]} {target}")
    return wrong


FILES = sorted(SRC.rglob("*.py"))


def test_every_module_has_a_layer() -> None:
    for path in FILES:
        layer_of(module_name(path))


@pytest.mark.parametrize("path", FILES, ids=lambda p: module_name(p))
def test_imports_go_only_to_the_left(path: Path) -> None:
    wrong = violations(module_name(path), path.read_text(encoding="utf-8"),
                       path.name == "__init__.py")
    assert not wrong, "\n".join(wrong)


def test_the_bench_analyses_are_in_the_analysis_layer() -> None:
    import emva
    import emva.bench
    import emva.digital

    for name in ("digital_keyon", "digital_keyon_many", "digital_sweep", "compare_diagrams"):
        assert getattr(emva.bench, name).__module__.startswith("emva.bench.")
        assert getattr(emva.digital, name) is getattr(emva.bench, name)  # the old place
    assert emva.digital_keyon is emva.bench.digital_keyon
    assert layer_of("emva.bench.keyon") == ANALYSIS
    assert layer_of("emva.digital.loop") == SIMULATOR


@pytest.mark.parametrize(("module", "source", "caught"), [
    ("emva.control", "from .simulate import simulate", True),
    ("emva.digital.sweep", "from ..bifurcation.sweep import SweepOptions", True),
    ("emva.digital.loop", "from .. import bench", True),
    ("emva.simulate", "def f():\n    from .keyon import keyon", True),  # lazy is no excuse
    ("emva.keyon", "def plot(self):\n    from .plotting.keyon import plot_keyon", False),
    ("emva.keyon", "def run(self):\n    from .plotting.keyon import plot_keyon", True),
    ("emva.digital", "def __getattr__(name):\n    from .. import bench", False),
    ("emva.simulate", "def __getattr__(name):\n    from . import bench", True),
    ("emva.keyon", "from .simulate import simulate\nimport emva.errors", False),
    ("emva.bifurcation.study", "def f():\n    from .. import __version__", False),
    ("emva.bifurcation.study", "from .. import keyon, report", True),
])
def test_the_checker_catches_a_wrong_import(module: str, source: str, caught: bool) -> None:
    assert bool(violations(module, source, is_package=module == "emva.digital")) == caught


# -- library errors speak of parameters and arguments, not command-line flags --
FLAG = re.compile(r"(?:^|[\s(/'\"`])--[a-z][a-z-]*")


def _raised_texts(tree: ast.AST):
    """(line, text) of the string constants inside every ``raise`` statement."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise) and node.exc is not None:
            for sub in ast.walk(node.exc):
                if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
                    yield node.lineno, sub.value


LIBRARY = [p for p in FILES if layer_of(module_name(p)) < PRESENTATION]


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: module_name(p))
def test_library_errors_name_no_flags(path: Path) -> None:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    flags = [f"line {n}: {t!r}" for n, t in _raised_texts(tree) if FLAG.search(t)]
    assert not flags, "\n".join(flags)


def test_the_flag_check_sees_a_flag() -> None:
    tree = ast.parse('raise ValueError(f"--dk {dk}: expected > 0")\n'
                     'raise ValueError("dk = 0: expected a step > 0 (-- not a flag)")')
    assert [n for n, t in _raised_texts(tree) if FLAG.search(t)] == [1]
