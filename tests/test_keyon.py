"""The key-on manoeuvre against the paper's numbers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import emva
from emva.cli import main
from emva.keyon import keyon, keyon_many, natural_rise_time
from emva.runner import LocalRunner


@pytest.fixture(scope="module")
def params() -> emva.Params:
    return emva.load_params()


def _bisect(predicate, lo: float, hi: float, tol: float = 0.02) -> float:
    """Smallest K in [lo, hi] with predicate(K) true, assuming monotone."""
    assert not predicate(lo) and predicate(hi)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if predicate(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def test_entry_threshold_matches_paper(params):
    # the paper: least K whose orbit enters Omega_o is 16.25 N
    def enters(K: float) -> bool:
        return keyon(params, K, catch=False, t_end=1.0, samples=2).reached

    k_entry = _bisect(enters, 15.5, 17.0)
    assert abs(k_entry - 16.25) <= 0.25, k_entry


def test_key_on_time_threshold_matches_paper(params):
    # the paper: t_k <= 100 ms needs K >= 17.6 N
    def fast(K: float) -> bool:
        r = keyon(params, K, catch=False, samples=2)
        return r.reached and r.t_k <= 0.1

    k_fast = _bisect(fast, 16.5, 19.0)
    assert abs(k_fast - 17.6) <= 0.4, k_fast
    # t_k decreases with the gain over the admissible range
    tks = [keyon(params, K, catch=False, samples=2).t_k for K in (18.0, 19.0, 20.0, 22.0)]
    assert all(a > b for a, b in zip(tks, tks[1:], strict=False))


def test_k22_enters_well_within_t_max_and_is_caught(params):
    r = keyon(params, 22.0)
    assert r.reached and r.t_k < 0.08
    assert r.spec_ok and r.caught
    # entry state is on the ellipse
    region = emva.TargetRegion.from_params(params)
    assert region.level(r.x_k, r.v_k) == pytest.approx(1.0, abs=1e-6)
    # the catch comes after the entry and ends at rest on the open stop
    assert r.t_seat > r.t_k
    assert r.trajectory.final["x"] == params["plant.x_max"]
    assert r.v_seat > 0


@pytest.mark.parametrize("imax", [12.0, 14.0, 16.0, 18.0])
def test_recommended_gains_meet_spec_for_every_current(params, imax):
    p = params.replace({"magnet.Imax": imax})
    for K in np.arange(19.0, 22.01, 0.5):
        r = keyon(p, float(K), catch=False, samples=4001)
        assert r.spec_ok, (imax, K, r.spec_failures)
        assert r.i_upper_max <= imax * (1 + 1e-9) and r.i_lower_max <= imax * (1 + 1e-9)


def test_currents_follow_the_request_and_saturate_at_imax(params):
    p = params.replace({"magnet.Imax": 12.0})
    r = keyon(p, 22.0, catch=False)
    # with 12 A the bound bites near the far stop: the current reaches Imax
    assert r.i_lower_max == pytest.approx(12.0, rel=1e-6)
    traj = r.trajectory
    lo, hi = traj.force_bounds()
    assert np.all(traj.u <= hi * (1 + 1e-12) + 1e-12)
    assert np.all(traj.u >= lo * (1 + 1e-12) - 1e-12)


def test_natural_rise_time_is_half_period_for_symmetric_stops(params):
    w = math.sqrt(params["plant.k"] / params["plant.m"])
    assert natural_rise_time(params) == pytest.approx(math.pi / w, rel=1e-12)


def test_dead_zone_without_kickoff_never_starts(params):
    law = emva.KeyOnLaw(K=22.0, eps=0.01, kickoff=None)
    # even off-centre, inside the equilibrium set of the dead zone
    r = keyon(params, 22.0, control=law, catch=False)
    assert not r.reached
    traj = emva.simulate(params, law, x_init=params.x0 + 1e-5, t_end=0.2)
    assert traj.status == "rest" and traj.final["x"] == params.x0 + 1e-5
    # the ideal law from the same offset starts at once
    ideal = emva.simulate(params, emva.KeyOnLaw(K=22.0, kickoff=None),
                          x_init=params.x0 + 1e-5, t_end=0.2)
    assert ideal.status == "completed" and len(ideal.events.of_kind("turn")) > 10


def test_dead_zone_with_kickoff_still_reaches_target(params):
    law = emva.KeyOnLaw.from_params(params, eps=0.02)
    r = keyon(params, 22.0, control=law, catch=False)
    assert r.reached and r.t_k <= 0.1


def test_energy_law_never_exceeds_target_energy(params):
    m, k, x0 = params["plant.m"], params["plant.k"], params.x0
    e_star = 0.5 * k * (params["plant.x_max"] - x0) ** 2
    for law in ("paper", "energy"):
        c = emva.KeyOnLaw.from_params(params, law=law, K=30.0)
        tr = emva.simulate(params, c, t_end=0.3, t_eval=20001)
        e = 0.5 * m * tr.v**2 + 0.5 * k * (tr.x - x0) ** 2
        if law == "energy":
            assert e.max() <= e_star * (1 + 1e-5)
        else:
            assert e.max() > 1.05 * e_star  # the paper's law keeps growing: impacts
            assert len(tr.events.of_kind("impact")) > 10


def test_keyon_many_parallel_equals_serial(params):
    gains = [16.0, 18.0, 22.0]
    with LocalRunner(2) as runner:
        par = keyon_many(params, gains, runner=runner, catch=False, samples=2)
    ser = keyon_many(params, gains, catch=False, samples=2)
    for a, b in zip(par, ser, strict=True):
        assert a.reached == b.reached
        if a.reached:
            assert a.t_k == b.t_k and a.x_k == b.x_k


def test_closed_target(params):
    law = emva.KeyOnLaw(K=22.0, kickoff=emva.Kickoff(1e-3, 15.0, "closed"))
    r = keyon(params, 22.0, target="closed", control=law)
    assert r.reached and r.x_k < params.x0 and r.caught
    assert r.trajectory.final["x"] == params["plant.x_min"]


@pytest.mark.parametrize("override, key", [
    ("target.x_open=8e-3", "target.x_open"),
    ("target.rx=-1e-4", "target.rx"),
    ("target.rv=0", "target.rv"),
    ("control.K=-1", "control.K"),
])
def test_bad_input_one_line_exit_2(capsys, override, key):
    code = main(["keyon", "--set", override])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and key in err and "Traceback" not in err


def test_negative_gain_api_error(params):
    with pytest.raises(emva.ParameterError, match="control.K"):
        keyon(params, -1.0)


def test_cli_json_list_for_several_gains(capsys):
    code = main(["keyon", "--K", "16", "22", "--json", "--no-catch", "--workers", "1"])
    assert code == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["K"] for r in rows] == [16.0, 22.0]
    need = {"reached", "t_k", "x_k", "v_k", "spec_ok", "i_upper_max", "i_lower_max", "caught",
            "t_seat", "v_seat", "t_n"}
    assert need <= set(rows[0])
    assert rows[0]["reached"] is False and rows[0]["t_k"] is None
    assert rows[1]["reached"] is True and rows[1]["t_k"] < 0.1


def test_cli_plot_writes_figure(tmp_path, capsys):
    out = tmp_path / "fig19.png"
    assert main(["keyon", "--plot", str(out)]) == 0
    assert out.stat().st_size > 10_000
    text = capsys.readouterr().out
    assert "70.2 ms" in text and "t_n" in text


def test_tabulated_preset_matches_the_closed_form_law():
    table = keyon(emva.load_params(preset="dibernardo2012_table"), 22.0)
    exact = keyon(emva.load_params(), 22.0)
    assert table.t_k == pytest.approx(exact.t_k, abs=1e-6)
    assert table.x_k == pytest.approx(exact.x_k, abs=1e-8)
    assert table.i_lower_max == pytest.approx(exact.i_lower_max, rel=1e-4)
