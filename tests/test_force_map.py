"""Tabulated force maps and the force-to-current inversion (model.md §1, eq. (3)).

A CSV force map written from the inverse-square law on a 0.1 mm grid must
give the trajectory of the inverse-square law; ``coil_currents`` must invert
either law exactly and report saturation above ``Imax``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from _support import KICK_T, bounce_law, frictionless, preset
from reference_sim import turning_points

import emva
from emva.magnet import CurrentSplit, ForceLaw

CURRENTS = np.linspace(0.0, 20.0, 21)  # A, beyond Imax = 18 A
GAPS = np.linspace(0.2e-3, 7.0e-3, 69)  # m, 0.1 mm apart, covering both coils' gaps


def write_force_map(path: Path, params: emva.Params) -> Path:
    """The inverse-square law of ``params`` sampled on the grid, as ``i,g,F`` CSV."""
    a, g0 = params["magnet.a"], params["magnet.g0"]
    lines = ["i,g,F"]
    for i in CURRENTS:
        for g in GAPS:
            lines.append(f"{float(i)!r},{float(g)!r},{float(a * i * i / (g + g0) ** 2)!r}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def force_map_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_force_map(tmp_path_factory.mktemp("forcemap") / "map.csv", preset())


def tabulated(params: emva.Params, csv_path: Path) -> emva.Params:
    return params.replace({"magnet.law": "table", "magnet.table": str(csv_path)})


def test_the_map_interpolates_the_law(force_map_csv: Path) -> None:
    params = preset()
    law = emva.force_law_from_params(params)
    table = emva.force_law_from_params(tabulated(params, force_map_csv))
    assert isinstance(table, emva.TabulatedForceMap)
    g = np.linspace(params["plant.xM"] - params["plant.x_max"], params["plant.x_max"], 777)
    for i in (3.0, 12.5, 18.0):
        np.testing.assert_allclose(table.force(i, g), law.force(i, g), rtol=1e-4)
    # the bounds the simulator uses (eq. (2)) agree as well
    x = np.linspace(params["plant.x_min"], params["plant.x_max"], 101)
    lo_t, hi_t = emva.Plant.from_params(tabulated(params, force_map_csv)).force_bounds(x)
    lo_i, hi_i = emva.Plant.from_params(params).force_bounds(x)
    np.testing.assert_allclose(lo_t, lo_i, rtol=1e-4)
    np.testing.assert_allclose(hi_t, hi_i, rtol=1e-4)


def test_full_coil_force_trajectory_matches_the_law(force_map_csv: Path) -> None:
    # The pulse asks more than the coil can give: the armature moves under
    # F(Imax, xM - x) all the way to the stop, so the map decides the motion.
    params = frictionless(impact__r=0.5)
    a = emva.simulate(params, bounce_law(), t_end=KICK_T + 5e-4)
    b = emva.simulate(tabulated(params, force_map_csv), bounce_law(), t_end=KICK_T + 5e-4)
    assert a.events.kind == b.events.kind
    ia, ib = a.events.of_kind("impact"), b.events.of_kind("impact")
    # the accumulation is summed once three impacts show its series (9 impacts; 21,
    # down to zeno_v, when only the zeno_v rule summed it)
    assert len(ia) >= 5
    np.testing.assert_allclose(ib.v, ia.v, rtol=1e-4, atol=1e-9)
    np.testing.assert_allclose(ib.t, ia.t, rtol=0, atol=1e-6)
    assert b.final == pytest.approx(a.final, rel=1e-4, abs=1e-9)


def test_closed_loop_with_the_map_matches_the_law(force_map_csv: Path) -> None:
    params = preset()  # K = 22 N, saturating near the stops, impacts after 80 ms
    law = emva.KeyOnLaw.from_params(params)
    a = emva.simulate(params, law, t_end=0.3)
    b = emva.simulate(tabulated(params, force_map_csv), law, t_end=0.3)
    ta, xa = turning_points(a.events)
    tb, xb = turning_points(b.events)
    assert ta.size == tb.size > 10
    np.testing.assert_allclose(xb, xa, rtol=0, atol=1e-8)
    ia, ib = a.events.of_kind("impact"), b.events.of_kind("impact")
    assert len(ia) == len(ib) > 10
    np.testing.assert_allclose(ib.v, ia.v, rtol=1e-4)


def test_catch_with_the_map_matches_the_law(force_map_csv: Path) -> None:
    params = preset()
    law = emva.KeyOnLaw.from_params(params)
    catch = emva.Catch.from_params(params)
    a = emva.simulate(params, law, catch=catch, t_end=0.3)
    b = emva.simulate(tabulated(params, force_map_csv), law, catch=catch, t_end=0.3)
    assert a.entry is not None and b.entry is not None
    assert b.entry.t == pytest.approx(a.entry.t, abs=1e-6)
    assert a.status == b.status == "held"
    assert b.final["x"] == a.final["x"] == params["plant.x_max"]
    assert b.final["t"] == pytest.approx(a.final["t"], abs=1e-5)


# -- force-to-current inversion -------------------------------------------------


def laws(csv_path: Path) -> dict[str, ForceLaw]:
    params = preset()
    return {"inverse_square": emva.force_law_from_params(params),
            "table": emva.TabulatedForceMap.from_csv(csv_path)}


def net_force(law: ForceLaw, split: CurrentSplit, x: np.ndarray, xm: float) -> np.ndarray:
    return law.force(split.i_lower, xm - x) - law.force(split.i_upper, x)


@pytest.mark.parametrize("name", ["inverse_square", "table"])
def test_coil_currents_realise_the_requested_force(name: str, force_map_csv: Path) -> None:
    params = preset()
    law = laws(force_map_csv)[name]
    xm, imax = params["plant.xM"], params["magnet.Imax"]
    rng = np.random.default_rng(20120905)
    x = rng.uniform(params["plant.x_min"], params["plant.x_max"], 400)
    # any force within the current-limited bounds of eq. (2)
    lo = -law.force(imax, x)
    hi = law.force(imax, xm - x)
    u = lo + (hi - lo) * rng.uniform(0.0, 1.0, x.size)
    u[:3] = 0.0
    split = emva.coil_currents(law, u, x, xm, imax)
    np.testing.assert_allclose(net_force(law, split, x, xm), u, rtol=1e-9, atol=1e-12)
    assert np.all((split.i_lower == 0.0) | (split.i_upper == 0.0))  # one coil pulls
    assert np.all(split.i_lower[u < 0] == 0.0) and np.all(split.i_upper[u > 0] == 0.0)
    assert np.all(split.i_lower <= imax * (1 + 1e-9)) and np.all(split.i_upper <= imax * (1 + 1e-9))
    assert not split.any_saturated


@pytest.mark.parametrize("name", ["inverse_square", "table"])
def test_coil_currents_report_saturation_above_imax(name: str, force_map_csv: Path) -> None:
    params = preset()
    law = laws(force_map_csv)[name]
    xm, imax = params["plant.xM"], params["magnet.Imax"]
    x = np.linspace(params["plant.x_min"], params["plant.x_max"], 50)
    opening = law.force(imax, xm - x)
    closing = law.force(imax, x)
    for factor in (1.0 + 1e-6, 1.1, 3.0):
        split = emva.coil_currents(law, factor * opening, x, xm, imax)
        assert np.all(split.saturated) and np.all(split.i_lower > imax)
        split = emva.coil_currents(law, -factor * closing, x, xm, imax)
        assert np.all(split.saturated) and np.all(split.i_upper > imax)
        if name == "inverse_square" or factor < 1.2:  # the table ends at 20 A
            np.testing.assert_allclose(net_force(law, split, x, xm), -factor * closing,
                                       rtol=1e-9)
    # exactly at the bound: Imax itself, not saturated
    split = emva.coil_currents(law, opening, x, xm, imax)
    assert not split.any_saturated
    np.testing.assert_allclose(split.i_lower, imax, rtol=1e-9)


# A force map that cannot be used is refused when the parameter set is loaded
# (``emva params show`` included), not at the first simulation.
def _bad_maps(good: Path) -> dict[str, bytes | None]:
    text = good.read_text()
    lines = text.splitlines()
    return {
        "missing": None,
        "binary": bytes(range(256)) * 4,
        "incomplete": "\n".join(lines[:-5]).encode(),  # a few grid nodes lost
        "header only": b"i,g,F\n",
        "text in a number": text.replace(lines[3].split(",")[2], "about 3 N", 1).encode(),
    }


@pytest.mark.parametrize("kind", ["missing", "binary", "incomplete", "header only",
                                  "text in a number"])
def test_a_bad_force_map_is_refused_at_load(kind: str, force_map_csv: Path, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    from emva.cli import main

    content = _bad_maps(force_map_csv)[kind]
    csv_path = tmp_path / "map.csv"
    if content is not None:
        csv_path.write_bytes(content)
    overrides = ["magnet.law=table", f"magnet.table={str(csv_path)!r}"]
    with pytest.raises(emva.ParameterError, match="magnet.table"):
        emva.load_params(overrides=overrides)
    assert main(["params", "show", *sum((["--set", o] for o in overrides), [])]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("emva: error: magnet.table")


def test_a_shown_table_set_loads_again(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    """``emva params show > my.toml`` of a tabulated set gives a file that loads: the
    keys the table law does not use (a, g0) are written as placeholders."""
    from emva.cli import main

    assert main(["params", "show", "--preset", "dibernardo2012_table"]) == 0
    text = capsys.readouterr().out
    table = emva.load_params(preset="dibernardo2012_table").table_path()
    path = tmp_path / "mine.toml"
    path.write_text(text.replace(f'"{table.name}"', repr(str(table)).replace("'", '"')))
    again = emva.load_params(path)
    assert again["magnet.law"] == "table" and again["magnet.a"] == 0.0
