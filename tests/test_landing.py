"""The catch after the key-on: the soft-landing law against the feed-forward baseline."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from _support import preset, variant

from emva.cli import main as cli_main
from emva.errors import ParameterError
from emva.keyon import keyon
from emva.landing import LandingLaw, landing_limits
from emva.magnet import force_law_from_params


def test_feedforward_catch_keeps_todays_seating_speed():
    r = keyon(preset(), 22.0, landing="feedforward", keep_trajectory=False)
    # the paper's catch slams the armature on the stop (1.335 m/s before this law existed)
    assert r.v_seat == pytest.approx(1.335, abs=2e-3)
    assert r.landing.v_contact == r.v_seat
    assert not r.landing.soft and "contact speed" in r.landing.binding


@pytest.mark.parametrize("changes", [
    {},
    {"friction__Fc": 3.0, "friction__Fs": 10.0},
    {"friction__Fc": 5.0, "friction__Fs": 16.0, "control__K": 24.0},
    {"plant__k": 1.15e5},
    {"plant__m": 0.12},
    {"magnet__Imax": 16.0},
    {"impact__r": 0.8},
])
def test_soft_landing_on_the_ideal_loop(changes):
    params = variant(**changes)
    r = keyon(params, params["control.K"], landing="soft", keep_trajectory=False)
    s = r.landing
    assert r.caught and s.soft and s.feasible and s.binding is None
    assert s.v_contact <= 0.02
    assert s.max_rebound <= 5e-6
    assert 0 < s.t_landing < 0.03
    # holding with the stated margin over the springs, below the feed-forward current
    limits = landing_limits(params, force_law_from_params(params), LandingLaw.from_params(params),
                            "open", params["magnet.Imax"])
    assert s.i_hold == pytest.approx(limits.i_hold)
    assert limits.i_hold_min < s.i_hold < params["control.catch_current"]


def test_holding_current_is_the_closed_form_of_the_inverse_square_law():
    p = preset()
    limits = landing_limits(p, force_law_from_params(p), LandingLaw.from_params(p), "open", 18.0)
    g = p["plant.xM"] - p["plant.x_max"]
    spring = p["plant.k"] * (p["plant.x_max"] - p.x0)
    a, g0 = p["magnet.a"], p["magnet.g0"]
    assert limits.i_hold_min == pytest.approx((g + g0) * math.sqrt(spring / a), rel=1e-9)
    assert limits.i_hold == pytest.approx(limits.i_hold_min * math.sqrt(1.2), rel=1e-9)


def test_too_little_current_to_hold_names_the_binding_limit():
    r = keyon(variant(magnet__Imax=12.0), 22.0, landing="soft", keep_trajectory=False)
    assert not r.landing.feasible
    assert r.landing.binding.startswith("holding current")
    assert "12.00 A" in r.landing.binding


def test_ideal_energy_estimate_splits_the_run_into_its_phases():
    r = keyon(preset(), 22.0, landing="soft", keep_trajectory=False)
    e = r.energy
    assert e.basis == "estimate"
    assert e.keyon_J + e.landing_J + e.hold_J == pytest.approx(e.total_J, rel=1e-12)
    assert e.hold_W == pytest.approx(preset()["coil.R"] * r.landing.i_hold ** 2)
    ff = keyon(preset(), 22.0, landing="feedforward", keep_trajectory=False)
    # the feed-forward catch holds with 18 A: more holding power than the soft catch
    assert ff.energy.hold_W == pytest.approx(0.5 * 18.0 ** 2)
    assert ff.energy.hold_W > e.hold_W


def test_landing_parameters_are_validated():
    with pytest.raises(ParameterError, match="landing"):
        keyon(preset(), 22.0, landing="gentle")
    with pytest.raises(ParameterError, match="landing.v_contact"):
        variant(landing__v_contact=0.0)
    with pytest.raises(ParameterError, match="landing.v_plan"):
        LandingLaw(v_plan=0.0)
    with pytest.raises(ParameterError, match="landing.v_plan"):
        variant(landing__v_plan=-0.01)


def test_cli_json_has_the_landing_and_energy_keys(capsys):
    assert cli_main(["keyon", "--K", "22", "--landing", "soft", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["landing"]) >= {"kind", "v_contact", "rebounds", "max_rebound", "t_landing",
                                   "i_hold", "feasible", "binding"}
    assert set(out["energy"]) >= {"keyon_J", "landing_J", "hold_W", "copper_J",
                                  "peak_current_A", "peak_power_W"}
    assert out["landing"]["kind"] == "soft" and out["landing"]["v_contact"] <= 0.02


def test_bench_phases_sum_to_the_supply_energy_of_the_whole_run():
    from emva.digital import digital_keyon

    r = digital_keyon(preset(), 22.0, landing="feedforward", keep_trajectory=False)
    e = r.energy
    assert e.basis == "bench" and r.caught
    assert e.keyon_J + e.landing_J + e.hold_J == pytest.approx(e.total_J, rel=1e-12)
    assert np.isfinite(e.hold_W) and e.hold_W > 0
    # holding 17.5 A (Imax less the outer band) on the hysteresis loop: about R i^2
    assert e.hold_W == pytest.approx(0.5 * 17.5 ** 2, rel=0.1)
    assert e.peak_current_A <= 18.0 + 1e-9
