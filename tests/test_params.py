"""Parameter files: parsing, validation, overrides.

Every validation rule is checked through the API (:class:`ParameterError`
naming the key) and through the command line (exit status 2, exactly one
line on stderr naming the key, no traceback).
"""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from _strategies import raw_params
from _support import preset
from hypothesis import given, settings
from hypothesis import strategies as st

import emva
from emva.cli import main as cli_main
from emva.params import SCHEMA, parse_override, validate

Mutation = dict[str, Any]  # {"section.key": value}; value DELETE removes the key
DELETE = object()


def preset_raw() -> dict[str, dict[str, Any]]:
    return copy.deepcopy(preset().to_dict())


def mutated(changes: Mutation) -> dict[str, dict[str, Any]]:
    raw = preset_raw()
    for dotted, value in changes.items():
        section, _, key = dotted.partition(".")
        if not key:
            if value is DELETE:
                del raw[section]
            else:
                raw[section] = value
        elif value is DELETE:
            del raw[section][key]
        else:
            raw.setdefault(section, {})[key] = value
    return raw


# (case id, mutation of the preset, key the message must name, TOML-expressible)
RULES: list[tuple[str, Mutation, str]] = [
    ("unknown-key", {"plant.mass": 0.15}, "plant.mass"),
    ("unknown-section", {"plants": {"m": 0.15}}, "plants"),
    ("missing-key", {"friction.Fs": DELETE}, "friction.Fs"),
    ("missing-key-plant", {"plant.k": DELETE}, "plant.k"),
    ("missing-section", {"impact": DELETE}, "impact"),
    ("nan", {"plant.m": math.nan}, "plant.m"),
    ("inf", {"friction.Fc": math.inf}, "friction.Fc"),
    ("minus-inf", {"friction.b": -math.inf}, "friction.b"),
    ("huge-integer", {"plant.k": 10**400}, "plant.k"),
    ("not-a-number", {"plant.m": "heavy"}, "plant.m"),
    ("zero-mass", {"plant.m": 0.0}, "plant.m"),
    ("negative-mass", {"plant.m": -0.15}, "plant.m"),
    ("zero-stiffness", {"plant.k": 0.0}, "plant.k"),
    ("negative-stiffness", {"plant.k": -1.0e5}, "plant.k"),
    ("Fs-below-Fc", {"friction.Fs": 3.9}, "friction.Fs"),
    ("x_min-equals-x_max", {"plant.x_min": 6.72e-3}, "plant.x_min"),
    ("x_min-above-x_max", {"plant.x_min": 6.8e-3, "plant.x_max": 6.5e-3}, "plant.x_min"),
    ("x_min-zero", {"plant.x_min": 0.0}, "plant.x_min"),
    ("x_min-negative", {"plant.x_min": -1e-4}, "plant.x_min"),
    ("x_max-at-xM", {"plant.x_max": 7.0e-3}, "plant.x_max"),
    ("x_max-beyond-xM", {"plant.x_max": 7.5e-3}, "plant.x_max"),
    ("r-negative", {"impact.r": -0.1}, "impact.r"),
    ("r-above-one", {"impact.r": 1.01}, "impact.r"),
    # physical bounds (the reasons are in the keys' docs), each just outside
    ("sample-period-below-1us", {"sensor.sample_period": 0.9e-6}, "sensor.sample_period"),
    ("quantum-below-1nm", {"sensor.quantum": 0.5e-9}, "sensor.quantum"),
    ("kickoff-time-below-1us", {"control.kickoff_time": 0.9e-6}, "control.kickoff_time"),
    ("kickoff-time-1e-300", {"control.kickoff_time": 1e-300}, "control.kickoff_time"),
    ("rx-below-a-thousandth-of-the-stroke", {"target.rx": 6.4e-6}, "target.rx"),
    ("rv-below-1mm-per-s", {"target.rv": 0.9e-3}, "target.rv"),
    ("coil-R-below-1mohm", {"coil.R": 0.9e-3}, "coil.R"),
    ("inductance-below-10uH", {"coil.L_leak": 1e-6, "coil.L_c": 1e-8}, "coil.L_leak"),
    ("band-crossed-in-under-1us", {"coil.band": 0.013}, "coil.band"),
    ("band-under-1us-at-1000V", {"coil.V": 1000.0, "coil.band": 1.0, "coil.outer_band": 2.0},
     "coil.band"),
    ("cutoff-below-1Hz", {"sensor.filter_cutoff": 0.9}, "sensor.filter_cutoff"),
    ("order-6-cutoff-below-a-300th-of-the-rate",
     {"sensor.filter_order": 6, "sensor.filter_cutoff": 47.0}, "sensor.filter_cutoff"),
    ("order-3-cutoff-below-a-10000th-of-the-rate",
     {"sensor.filter_order": 3, "sensor.filter_cutoff": 1.4}, "sensor.filter_cutoff"),
]


def write_toml(path: Path, raw: dict[str, Any]) -> Path:
    # tomli_w writes nan/inf as TOML's nan/inf; huge ints as plain digits
    path.write_text(tomli_w.dumps(raw), encoding="utf-8")
    return path


@pytest.mark.parametrize(("case", "changes", "key"), RULES, ids=[r[0] for r in RULES])
def test_api_rejects_with_the_key_named(case: str, changes: Mutation, key: str,
                                        tmp_path: Path) -> None:
    raw = mutated(changes)
    with pytest.raises(emva.ParameterError) as exc:
        validate(raw)
    assert key in str(exc.value)
    assert "\n" not in str(exc.value)
    # the same through a TOML file
    path = write_toml(tmp_path / f"{case}.toml", raw)
    with pytest.raises(emva.ParameterError) as exc:
        emva.load_params(path)
    assert key in str(exc.value) and "\n" not in str(exc.value)


def check_cli_error(code: int, err: str, key: str) -> None:
    assert code == 2
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("emva: error: ") and key in lines[0]
    assert "Traceback" not in err


@pytest.mark.parametrize(("case", "changes", "key"), RULES, ids=[r[0] for r in RULES])
def test_cli_rejects_a_file_with_one_line_and_status_2(
        case: str, changes: Mutation, key: str, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    path = write_toml(tmp_path / f"{case}.toml", mutated(changes))
    code = cli_main(["params", "show", "--params", str(path)])
    out, err = capsys.readouterr()
    check_cli_error(code, err, key)
    assert out == ""


# --set overrides of the rules a single value can break
SET_RULES = [
    ("plant.mass=0.15", "plant.mass"), ("plant.m=nan", "plant.m"),
    ("friction.Fc=inf", "friction.Fc"),
    ("plant.m=0", "plant.m"), ("plant.k=-1", "plant.k"), ("friction.Fs=1", "friction.Fs"),
    ("plant.x_min=0.00672", "plant.x_min"), ("plant.x_min=0", "plant.x_min"),
    ("plant.x_max=0.007", "plant.x_max"), ("impact.r=1.5", "impact.r"),
    ("impact.r=-0.5", "impact.r"), ("plant.k=1" + "0" * 400, "plant.k"),
    ("plant.m=heavy", "plant.m"), ("friction.Fc", "friction.Fc"),
    ("sensor.sample_period=0.9e-6", "sensor.sample_period"),
    ("sensor.quantum=0.5e-9", "sensor.quantum"), ("control.kickoff_time=1e-300", "control"),
    ("target.rx=6.4e-6", "target.rx"), ("target.rv=0.9e-3", "target.rv"),
    ("coil.R=0.9e-3", "coil.R"), ("coil.band=0.013", "coil.band"),
    ("sensor.filter_cutoff=0.9", "sensor.filter_cutoff"),
]


@pytest.mark.parametrize(("override", "key"), SET_RULES)
def test_cli_rejects_a_bad_override(override: str, key: str,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    code = cli_main(["params", "show", "--set", override])
    _, err = capsys.readouterr()
    check_cli_error(code, err, key)
    with pytest.raises(emva.ParameterError):
        emva.load_params(overrides=[override])


def test_a_tiny_inductance_names_both_of_its_keys(capsys: pytest.CaptureFixture[str]) -> None:
    # L(g) = L_leak + L_c / (g + L_g0) at the widest gap, 1e-6 + 1e-8 / 7.72e-3 H
    code = cli_main(["keyon", "--digital", "--set", "coil.L_leak=1e-6",
                     "--set", "coil.L_c=1e-8"])
    _, err = capsys.readouterr()
    check_cli_error(code, err, "coil.L_leak")
    assert "coil.L_c" in err
    # a valve with a wider stroke has its widest gap, and so its least inductance, further out
    wide = {"plant.xM": 0.02, "plant.x_min": 1e-3, "plant.x_max": 0.019,
            "target.x_open": 0.018, "target.x_closed": 2e-3}
    with pytest.raises(emva.ParameterError, match="g = 0.019"):
        emva.load_params(overrides={**wide, "coil.L_leak": 0.0, "coil.L_c": 2e-7})
    # 2e-7 / (0.019 + 1e-3) = 10 uH: just inside (with a band the current takes 1 us to cross)
    assert emva.load_params(overrides={**wide, "coil.L_leak": 1e-9, "coil.L_c": 2e-7,
                                       "coil.band": 0.6, "coil.outer_band": 0.8})


def test_the_hysteresis_band_bound_scales_with_the_coil() -> None:
    # 2 band L / V >= 1 us: four times the inductance allows a quarter of the band
    p = preset()
    g = max(p["plant.x_max"], p["plant.xM"] - p["plant.x_min"])
    for l_leak, volts in [(0.2e-3, 12.0), (0.8e-3, 12.0), (0.2e-3, 48.0)]:
        l_min = l_leak + p["coil.L_c"] / (g + p["coil.L_g0"])
        least = 1e-6 * volts / (2 * l_min)
        base = {"coil.L_leak": l_leak, "coil.V": volts, "coil.outer_band": 0.5}
        assert p.replace({**base, "coil.band": least * 1.001})["coil.band"] > least
        with pytest.raises(emva.ParameterError, match="coil.band"):
            p.replace({**base, "coil.band": least * 0.999})


def test_console_command_exit_status_and_one_line(tmp_path: Path) -> None:
    """The installed ``emva`` command itself (a subprocess, as a user runs it)."""
    path = write_toml(tmp_path / "bad.toml", mutated({"friction.Fs": 3.0}))
    script = Path(sys.executable).with_name("emva")  # the console script pip installed
    fallback = [sys.executable, "-c", "import sys; from emva.cli import main; sys.exit(main())"]
    command = [str(script)] if script.exists() else fallback
    proc = subprocess.run([*command, "simulate", "--params", str(path)],
                          capture_output=True, text=True, timeout=120)
    check_cli_error(proc.returncode, proc.stderr, "friction.Fs")
    assert proc.stdout == ""


def test_set_overrides_apply(capsys: pytest.CaptureFixture[str]) -> None:
    code = cli_main(["params", "show", "--json", "--set", "friction.Fc=3.5",
                     "--set", "impact.r=0.25", "--set", "control.kickoff_pulses=2",
                     "--set", "friction.Fc=3.0"])  # repeated: the last wins
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    shown = json.loads(out)
    assert shown["friction"]["Fc"] == 3.0
    assert shown["impact"]["r"] == 0.25
    assert shown["control"]["kickoff_pulses"] == 2
    assert shown["plant"] == preset().to_dict()["plant"]
    p = emva.load_params(overrides=["friction.Fc=3.5", "impact.r=0.25"])
    assert p["friction.Fc"] == 3.5 and p["impact.r"] == 0.25
    assert emva.load_params(overrides={"friction.Fc": 3.5}) == p.replace({"impact.r": 0.5})


def test_params_show_json_is_the_resolved_set(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["params", "show", "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    expected = preset().to_dict()
    assert {s: shown[s] for s in expected} == expected
    assert set(shown) == set(expected) | {"source", "digest"}
    assert shown["source"] == "preset dibernardo2012"
    assert shown["digest"] == preset().digest()


def test_params_show_toml_reloads_to_the_same_set(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["params", "show", "--set", "friction.b=5"]) == 0
    path = tmp_path / "shown.toml"
    path.write_text(capsys.readouterr().out, encoding="utf-8")
    assert emva.load_params(path).to_dict() == preset().replace({"friction.b": 5.0}).to_dict()


def test_preset_and_file_are_exclusive(capsys: pytest.CaptureFixture[str],
                                       tmp_path: Path) -> None:
    path = write_toml(tmp_path / "ok.toml", preset_raw())
    # a usage error: main returns the status like every other bad input
    assert cli_main(["params", "show", "--preset", "dibernardo2012", "--params", str(path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_unknown_preset_names_the_available_ones(capsys: pytest.CaptureFixture[str]) -> None:
    code = cli_main(["params", "show", "--preset", "nosuchvalve"])
    check_cli_error(code, capsys.readouterr().err, "nosuchvalve")
    assert "dibernardo2012" in str(pytest.raises(emva.ParameterError,
                                                 emva.load_params, preset="nosuchvalve").value)


# -- hypothesis: the parser -----------------------------------------------------


@settings(max_examples=60)
@given(raw=raw_params())
def test_random_valid_values_round_trip_through_toml(raw: dict[str, Any],
                                                     tmp_path_factory: pytest.TempPathFactory
                                                     ) -> None:
    path = tmp_path_factory.mktemp("rt") / "p.toml"
    path.write_text(tomli_w.dumps(raw), encoding="utf-8")
    loaded = emva.load_params(path)
    for section, keys in raw.items():
        for key, value in keys.items():
            assert loaded[f"{section}.{key}"] == value  # floats exactly
    assert loaded.to_dict() == validate(raw).to_dict()
    # and once more through the TOML the set writes itself
    again = tmp_path_factory.mktemp("rt2") / "p.toml"
    again.write_text(loaded.to_toml(), encoding="utf-8")
    assert emva.load_params(again).to_dict() == loaded.to_dict()
    assert emva.load_params(again).digest() == loaded.digest()


_SCALARS = (st.floats() | st.integers() | st.integers(-10**500, 10**500) | st.booleans()
            | st.text(max_size=8) | st.none() | st.just(math.nan))
_VALUES = st.recursive(_SCALARS, lambda inner: st.lists(inner, max_size=3)
                       | st.dictionaries(st.text(max_size=5), inner, max_size=3), max_leaves=6)
_SECTION_NAMES = st.sampled_from(list(SCHEMA)) | st.text(max_size=6)
_KEY_NAMES = st.sampled_from(sorted({k.name for keys in SCHEMA.values() for k in keys})) \
    | st.text(max_size=6)


@st.composite
def garbage(draw: st.DrawFn) -> Any:
    """The preset with a few entries replaced by anything at all, or anything at all."""
    if draw(st.booleans()):
        return draw(_VALUES)
    raw: dict[Any, Any] = preset_raw()
    for _ in range(draw(st.integers(1, 4))):
        section = draw(_SECTION_NAMES)
        if draw(st.integers(0, 5)) == 0:
            raw[section] = draw(_VALUES)
        elif isinstance(raw.get(section), dict):
            raw[section][draw(_KEY_NAMES)] = draw(_VALUES)
        else:
            raw[section] = {draw(_KEY_NAMES): draw(_VALUES)}
    return raw


@settings(max_examples=150)
@given(raw=garbage())
def test_garbage_raises_parameter_error_only(raw: Any) -> None:
    try:
        validate(raw)
    except emva.ParameterError as exc:
        assert "\n" not in str(exc)


def as_toml(raw: Any) -> str:
    """TOML text of ``raw`` where TOML can hold it, else its repr (garbage too)."""
    try:
        return tomli_w.dumps(raw)
    except (TypeError, ValueError, AttributeError):
        return repr(raw)


@settings(max_examples=100)
@given(text=st.text(max_size=200) | st.builds(as_toml, garbage()))
def test_garbage_files_raise_parameter_error_only(text: str,
                                                  tmp_path_factory: pytest.TempPathFactory
                                                  ) -> None:
    path = tmp_path_factory.mktemp("g") / "p.toml"
    path.write_text(text, encoding="utf-8")
    try:
        emva.load_params(path)
    except emva.ParameterError as exc:
        assert "\n" not in str(exc)


@settings(max_examples=150)
@given(text=st.text(max_size=40)
       | st.builds("{}.{}={}".format, _SECTION_NAMES, _KEY_NAMES, st.text(max_size=12)))
def test_garbage_overrides_raise_parameter_error_only(text: str) -> None:
    try:
        parse_override(text)
        emva.load_params(overrides=[text])
    except emva.ParameterError as exc:
        assert "\n" not in str(exc)


# -- just inside the physical bounds the simulators run to an answer ----------------

RUN_LIMITS = {"max_steps", "max_events", "step_size_underflow"}
SMALL_VALVE = {"plant.m": 0.05, "plant.k": 4e4, "plant.xM": 4e-3, "plant.x_min": 0.2e-3,
               "plant.x_max": 3.8e-3, "friction.Fc": 2.0, "friction.Fs": 5.0,
               "magnet.Imax": 6.0, "control.catch_current": 6.0, "control.kickoff_force": 8.0,
               "target.x_open": 3.6e-3, "target.x_closed": 0.4e-3, "target.rx": 0.2e-3}


def just_inside(p: emva.Params) -> dict[str, dict[str, Any]]:
    """Overrides at (or a hair inside) each physical bound of ``p``'s valve."""
    stroke = p["plant.x_max"] - p["plant.x_min"]
    wide = max(p["plant.x_max"], p["plant.xM"] - p["plant.x_min"])
    l_min = p["coil.L_leak"] + p["coil.L_c"] / (wide + p["coil.L_g0"])
    return {
        "sample_period": {"sensor.sample_period": 1e-6},
        "quantum": {"sensor.quantum": 1e-9},
        "kickoff_time": {"control.kickoff_time": 1e-6},
        # the first step (1 us) stopped one ulp short of the pulse's end, and the step
        # after that ulp-long one underflowed (got step_size_underflow in all three runs)
        "kickoff_time_one_ulp_above": {"control.kickoff_time": math.nextafter(1e-6, 1.0)},
        "rx_rv": {"target.rx": 1.0001e-3 * stroke, "target.rv": 1e-3},
        "R": {"coil.R": 1e-3},
        # 10 uH at the widest gap, with the band the current then takes 1 us to cross
        "inductance": {"coil.L_leak": 1e-5, "coil.L_c": 0.0, "coil.band": 0.61,
                       "coil.outer_band": 0.8},
        "band": {"coil.band": 1.001e-6 * p["coil.V"] / (2 * l_min),
                 "coil.outer_band": 4e-6 * p["coil.V"] / (2 * l_min)},
        "cutoff_order_6": {"sensor.filter_order": 6,
                           "sensor.filter_cutoff": 1.001 / (300 * p["sensor.sample_period"])},
        "cutoff_1Hz": {"sensor.filter_cutoff": 1.0},
    }


@pytest.mark.parametrize("valve", ["preset", "small"])
def test_sets_just_inside_the_physical_bounds_run_to_an_answer(valve: str) -> None:
    base = preset() if valve == "preset" else preset().replace(SMALL_VALVE)
    for name, changes in just_inside(base).items():
        p = base.replace(changes)
        law = emva.KeyOnLaw.from_params(p)
        runs = {"simulate": emva.simulate(p, law, t_end=0.1),
                "keyon": emva.keyon(p, p["control.K"], catch=True).trajectory,
                "digital": emva.digital_keyon(p, p["control.K"]).trajectory}
        for kind, traj in runs.items():
            assert traj.status not in RUN_LIMITS, (name, kind, traj.status)
            assert math.isfinite(traj.final["x"]) and math.isfinite(traj.final["v"])
            assert p["plant.x_min"] <= traj.final["x"] <= p["plant.x_max"], (name, kind)
