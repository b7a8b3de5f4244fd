"""Every option of every subcommand refuses its bad values: one line, exit 2, no work.

The options are read from the argument parsers themselves
(:func:`emva.cli.build_parser`), so an option added later is covered too: it
must take a value of a declared kind (``emva.cli._types``) or a fixed list of
choices, and the bad values fed to it are derived from that kind's domain
(0, negative, NaN, inf, 1e308, empty, wrong type, an unusable path, one value
too many). Commands are run in this process with the work replaced by a
sentinel: a bad value that got past the checks would reach it.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
from pathlib import Path

import pytest

from emva import cli
from emva.cli import _types as kinds
from emva.cli import build_parser, main


class ReachedWork(Exception):
    """The command passed every check and began its work."""


def _subcommands(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
        return
    for name, sub in subs[0].choices.items():
        yield from _subcommands(sub, (*path, name))


COMMANDS = dict(_subcommands(build_parser()))


def _valued(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    """The options and positionals that take a value."""
    return [a for a in parser._actions
            if a.nargs != 0 and not isinstance(a, argparse._SubParsersAction | argparse._HelpAction
                                               | argparse._VersionAction)]


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("options")
    a_file = d / "plain.txt"
    a_file.write_text("x\n")
    dist = d / "dist.toml"
    dist.write_text('[friction.Fc]\ndist = "normal"\nrel_std = 0.1\n')
    data = d / "free.csv"
    data.write_text("t,x\n0,0.00672\n0.001,0.006\n")
    return {"dir": d, "file": a_file, "dist": dist, "data": data}


def _base(command: tuple[str, ...], files: dict[str, Path]) -> list[str]:
    """The smallest valid command line (required arguments only)."""
    return {
        ("portrait",): ["--K", "10"],
        ("synth",): ["--out", str(files["dir"] / "synth.csv")],
        ("identify",): [str(files["data"])],
        ("robustness", "montecarlo"): [str(files["dist"])],
    }.get(command, [])


def _number_bad(t: kinds.Number) -> list[str]:
    bad = ["", "abc", "nan", "inf", "-inf", "1e308", "-1e308"]
    bad.append(repr(t.lo) if t.lo_open else repr(t.lo - max(1.0, abs(t.lo))))
    if t.lo >= 0:
        bad.append("-1e-3")  # a negative number in exponent notation: a value, refused
    if t.hi_open:
        bad.append(repr(t.hi))
    return bad


def _count_bad(t: kinds.Count) -> list[str]:
    bad = ["", "abc", "1.5", "nan", "inf", "1e308", str(t.lo - 1), str(t.hi + 1)]
    if t.lo >= 0:
        bad.append("-1")
    if t.odd:
        bad.append(str(t.lo + 1))
    return bad


def _unwritable() -> list[Path]:
    """Folders nothing can be written in, even by root: /proc (Linux)."""
    return [Path("/proc")] if Path("/proc/self").exists() else []


def bad_values(action: argparse.Action, files: dict[str, Path]) -> list[str]:
    t = action.type
    if t is None and action.choices is not None:
        return ["", "bogus"]
    if isinstance(t, kinds.Number):
        return _number_bad(t)
    if isinstance(t, kinds.Count):
        return _count_bad(t)
    if isinstance(t, kinds.Text):
        return ["", "   "]
    if isinstance(t, kinds.NameList):
        return ["", ",", "Fc,"]
    if isinstance(t, kinds.Override):
        return ["", "x", "=1", "friction=1", ".Fc=1"]
    if isinstance(t, kinds.GainList):
        return ["", "abc", "nan", "inf", "1e308", "-1", "10:5:1", "0:1e9:1e-9", "1,,2"]
    if isinstance(t, kinds.Address):
        return ["", "0", "-1", "tcp://", "host:0", "host:99999", "tcp://host"]
    if isinstance(t, kinds.OutputFile):
        s = t.suffixes[0]
        d = files["dir"]
        folder = d / f"a-folder{s}"
        folder.mkdir(exist_ok=True)
        return ["", str(d), str(folder), str(d / f"missing-folder/x{s}"),
                str(files["file"] / f"x{s}"), str(d / "x.unknown-suffix"),
                *(str(u / f"emva-x{s}") for u in _unwritable())]
    if isinstance(t, kinds.OutputFolder):
        d = files["dir"]
        return ["", str(files["file"]), str(d / "missing-folder" / "out"),
                str(files["file"] / "out")] + [str(u / "emva-out") for u in _unwritable()]
    if isinstance(t, kinds.InputFile):
        return ["", str(files["dir"] / "no-such-file"), str(files["dir"])]
    raise AssertionError(f"{action.option_strings or action.dest}: takes a value of no declared "
                         f"kind ({t!r}); give it a type from emva.cli._types or choices")


def _a_good_value(action: argparse.Action) -> str:
    t = action.type
    if isinstance(t, kinds.Number):
        return repr((t.lo + t.hi) / 2)
    if isinstance(t, kinds.Count):
        return str(t.lo + 1 if t.odd and t.lo % 2 == 0 else t.lo)
    raise AssertionError(f"no good value known for {action.option_strings}")


def _cases(files: dict[str, Path]):
    for command, parser in COMMANDS.items():
        base = _base(command, files)
        for action in _valued(parser):
            opt = action.option_strings[0] if action.option_strings else None
            arity = action.nargs if isinstance(action.nargs, int) else 1  # --range LO HI
            for bad in bad_values(action, files):
                yield command, base, action, opt, [bad] * arity
            if isinstance(action, kinds.AtMost):
                yield command, base, action, opt, [_a_good_value(action)] * (
                    action.max_items + 1)


def _argv(command, base, action, opt, values) -> list[str]:
    if opt is None:  # a positional: the base's first word (its file argument)
        return [*command, values[0], *base[1:]]
    argv = list(base)
    if opt in argv:  # replace the base's value of this option
        i = argv.index(opt)
        del argv[i:i + 2]
    return [*command, *argv, opt, *values]


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch):
    """Each command's first step of work (loading the parameter set) raises ReachedWork."""
    def reached(args):
        raise ReachedWork
    for name in cli._command_names():
        module = importlib.import_module(f"emva.cli.{name}")
        if hasattr(module, "params_from_args"):
            monkeypatch.setattr(module, "params_from_args", reached)


def test_every_command_is_enumerated() -> None:
    names = {c[0] for c in COMMANDS}
    assert names == set(cli._command_names())
    assert ("robustness", "montecarlo") in COMMANDS and ("params", "show") in COMMANDS


def test_the_base_command_lines_pass_every_check(files, no_work) -> None:
    """So a refusal below is the bad value's doing."""
    for command in COMMANDS:
        if command in (("params", "list"), ("params", "schema")):
            continue
        with pytest.raises(ReachedWork):
            main([*command, *_base(command, files)])


def test_every_option_refuses_its_bad_values(files, no_work,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    failures, n = [], 0
    for command, base, action, opt, values in _cases(files):
        argv = _argv(command, base, action, opt, values)
        try:
            code = main(argv)
        except ReachedWork:
            code = "reached the work"
        out, err = capsys.readouterr()
        n += 1
        ok = (code == 2 and out == "" and err.count("\n") == 1
              and err.startswith("emva: error: "))
        if not ok:
            failures.append(f"{' '.join(argv)[:140]!r}: exit {code}, stderr {err!r}")
    assert not failures, f"{len(failures)} of {n} bad values not refused:\n" + "\n".join(
        failures[:30])
    assert n > 800, n


def test_parallel_options_refuse_zero_and_negative(files, no_work,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """--workers and --scheduler: one definition, the same refusal everywhere."""
    seen = 0
    for command, parser in COMMANDS.items():
        for action in _valued(parser):
            if action.option_strings and action.option_strings[0] in ("--workers",
                                                                      "--scheduler"):
                assert {"0", "-1"} <= set(bad_values(action, files))
                for bad in ("0", "-1"):
                    assert main([*command, *_base(command, files),
                                 action.option_strings[0], bad]) == 2
                    assert capsys.readouterr().err.count("\n") == 1
                seen += 1
    assert seen >= 7


def test_negative_numbers_in_exponent_notation_are_values() -> None:
    ns = build_parser().parse_args(["simulate", "--v-init", "-1e-3", "--x-init", "-.5e-3"])
    assert ns.v_init == -1e-3 and ns.x_init == -0.5e-3
    ns = build_parser().parse_args(["synth", "--offset", "-2E-6", "--out", "x.csv"])
    assert ns.offset == -2e-6


# -- the cases found by trying the command line as a user would -------------
@pytest.mark.parametrize(("argv", "words"), [
    (["simulate", "--t-end", "0"], "--t-end"),
    (["simulate", "--t-end", "1e308"], "--t-end"),
    (["portrait", "--K", "10", "--t-end", "0"], "--t-end"),
    (["keyon", "--K", "20", "21", "--workers", "0"], "--workers"),
    (["keyon", "--K", "20", "21", "--workers", "-1"], "--workers"),
    (["keyon", "--K", "1e308", "--plot", "k.png"], "--K"),
    (["synth", "--kind", "onset", "--gains", "", "--out", "s.csv"], "--gains"),
    (["bifurcation", "--dk", "1e-9"], "3e+10 gains"),
    (["bifurcation", "--dk", "0.002", "--samples", "10000"], "Poincaré points"),
    (["tune", "--dk", "1e-9"], "gains"),
    (["robustness", "montecarlo", "DIST", "--dk", "1e-6"], "gains"),
    (["robustness", "montecarlo", "DIST", "--K", "20", "--dk", "1"], "contradict"),
    (["simulate", "--open-loop", "--K", "5"], "contradict"),
    (["simulate", "--open-loop", "--no-kickoff"], "contradict"),
    (["synth", "--kind", "free", "--gains", "10,12", "--out", "s.csv"], "onset"),
    (["identify", "DATA", "--no-ga", "--population", "10"], "contradict"),
    (["sensitivity", "--sobol", "12"], "power of two"),
    (["sensitivity", "--t-end", "5", "--rate", "1e7"], "samples"),
    (["synth", "--rate", "1e8", "--t-end", "1", "--out", "s.csv"], "samples"),
])
def test_reported_cases_are_one_line_and_status_2(argv, words, files, no_work, tmp_path,
                                                  monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    argv = [str(files["dist"]) if a == "DIST" else str(files["data"]) if a == "DATA" else a
            for a in argv]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and words in err, err


@pytest.mark.parametrize("where", ["folder", "under a file", "missing folder"])
def test_an_unusable_output_is_refused_before_the_work(where, tmp_path, no_work,
                                                       capsys) -> None:
    earlier = tmp_path / "earlier.csv"
    earlier.write_text("an earlier result\n")
    target = {"folder": tmp_path, "under a file": earlier / "x.csv",
              "missing folder": tmp_path / "nope" / "x.csv"}[where]
    for option in ("--out", "--plot"):
        value = target if option == "--out" or where == "folder" else target.with_suffix(".png")
        assert main(["simulate", option, str(value)]) == 2  # refused before ReachedWork
        assert capsys.readouterr().err.count("\n") == 1
    assert earlier.read_text() == "an earlier result\n"


def test_a_failing_run_leaves_the_earlier_output_untouched(tmp_path, monkeypatch,
                                                           capsys) -> None:
    """The computation fails after the checks: the earlier file stays, no partial file."""
    out = tmp_path / "run.csv"
    out.write_text("an earlier result\n")

    def broken(self, path):
        Path(path).write_text("t,x,v,u\n0,")  # half a file, then the writer dies
        raise KeyboardInterrupt

    monkeypatch.setattr(importlib.import_module("emva.simulate").Trajectory, "to_csv", broken)
    assert main(["simulate", "--t-end", "0.01", "--out", str(out)]) == 130
    assert out.read_text() == "an earlier result\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]


def test_a_closed_stdout_pipe_ends_quietly() -> None:
    """``emva simulate --json | head -1``: no BrokenPipeError traceback."""
    import subprocess
    import sys

    code = ("import sys; from emva.cli import main; sys.exit(main(['simulate', '--json', "
            "'--t-end', '5']))")  # 360 kB: more than a pipe holds
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    first = proc.stdout.readline()
    proc.stdout.close()  # the reader leaves after one line, as head -1 does
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert first.strip() == b"{"
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert proc.returncode == 141


def test_every_option_has_help_stating_its_domain() -> None:
    for command, parser in COMMANDS.items():
        text = parser.format_help()
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                continue
            assert action.help, (command, action.option_strings or action.dest)
            if isinstance(action.type, kinds.Number):
                assert f"in {action.type.domain}" in " ".join(text.split()), (
                    command, action.option_strings)


def test_number_domains_are_finite_and_state_their_unit() -> None:
    """Every numeric option has a finite upper bound, and a unit unless dimensionless."""
    dimensionless = {"--range", "--impact-energy", "--bounds"}
    for command, parser in COMMANDS.items():
        for action in _valued(parser):
            t = action.type
            if isinstance(t, kinds.Number):
                assert math.isfinite(t.hi), (command, action.option_strings)
                assert t.unit or action.option_strings[0] in dimensionless, (
                    command, action.option_strings)


def test_atomic_output_keeps_the_old_file_on_error(tmp_path) -> None:
    from emva._files import atomic_output

    path = tmp_path / "fig.png"
    path.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_output(path) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png" and tmp != path
        tmp.write_bytes(b"half")
        raise RuntimeError("writer failed")
    assert path.read_bytes() == b"old" and os.listdir(tmp_path) == ["fig.png"]
    with atomic_output(path) as tmp:
        tmp.write_bytes(b"new")
    assert path.read_bytes() == b"new" and os.listdir(tmp_path) == ["fig.png"]
