"""The soft landing on the virtual bench: its planning flight, and landings on several valves."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _support import preset, variant

from emva import _landing_law as LL
from emva.digital import DigitalChain, digital_keyon
from emva.digital.loop import DigitalLoop
from emva.keyon import Catch, KeyOnLaw
from emva.landing import LandingLaw
from emva.target import TargetRegion


def _packed(params):
    loop = DigitalLoop(params, KeyOnLaw.from_params(params),
                       target=TargetRegion.from_params(params, "open"), stop_at_target=False,
                       catch=Catch(params["control.catch_current"], "open"),
                       landing=LandingLaw.from_params(params))
    return loop.L, loop.force.data


@pytest.mark.parametrize("d, w", [(3e-3, 3.0), (1e-3, 2.0), (2e-4, 1.0)])
def test_flight_without_current_or_friction_keeps_the_spring_energy(d, w):
    # no current and no friction: 1/2 m w^2 + 1/2 k s^2 is conserved along the flight, so
    # the speed at the stop is a closed form (s: the spring stretch, s0 at the stop)
    p = variant(friction__Fc=0.0, friction__Fs=0.0, friction__b=0.0)
    L, M = _packed(p)
    m, k = p["plant.m"], p["plant.k"]
    s0 = p["plant.x_max"] - p.x0
    w_stop = math.sqrt(w * w - k / m * (s0 ** 2 - (s0 - d) ** 2))
    v, t, i = LL.flight(L, M, d, w, 0.0, 0.0, math.inf)
    assert i == 0.0
    assert v == pytest.approx(w_stop, rel=2e-3)
    # and the time agrees with the harmonic motion's to the step
    om = math.sqrt(k / m)
    amp = math.hypot(s0 - d, w / om)
    t_exact = (math.asin(s0 / amp) - math.asin((s0 - d) / amp)) / om
    assert t == pytest.approx(t_exact, abs=2 * L[LL.L_DT_PRED])


def test_flight_turns_back_short_of_the_stop():
    L, M = _packed(preset())
    assert LL.flight(L, M, 1e-3, 0.2, 0.0, 0.0, math.inf)[0] == -1.0


def test_planned_level_is_the_least_that_arrives_at_v_plan():
    L, M = _packed(preset())
    d, w, i = 2e-3, 1.6, 8.0
    level, v, t, ic = LL.plan_level(L, M, d, w, i, math.inf)
    assert 0.0 < level < L[LL.L_IMAX]
    assert v >= L[LL.L_VPLAN]
    below = LL.flight(L, M, d, w, i, level - 1e-2 * L[LL.L_IMAX], math.inf)[0]
    assert below < L[LL.L_VPLAN]


def test_tracking_current_balances_the_springs_at_the_planned_speed():
    p = preset()
    L, M = _packed(p)
    # at the planned speed the force cancels the spring and the friction at that gap
    from emva._force import force_ig

    d = 1e-4
    i = LL.track_current(L, M, d, L[LL.L_VPLAN])
    spring = p["plant.k"] * (p["plant.x_max"] - d - p.x0)
    friction = LL.stribeck(L, L[LL.L_VPLAN])
    assert force_ig(M, i, L[LL.L_GSTOP] + d) == pytest.approx(spring + friction, rel=1e-9)


# Before the planned landing the bench touched at 0.38-0.48 m/s for every Imax from 14 to
# 18 A and was never held within 0.25 s.
@pytest.mark.parametrize("imax", [14.0, 15.0, 16.0, 17.0, 18.0])
def test_bench_soft_landing_for_every_current_limit(imax):
    r = digital_keyon(variant(magnet__Imax=imax), 22.0, landing="soft", keep_trajectory=False)
    s = r.landing
    assert r.caught and s.soft and s.feasible and s.binding is None
    assert s.v_contact <= 0.1
    assert s.max_rebound <= 5e-6
    assert 0.0 < s.t_landing < 0.03


@pytest.mark.parametrize("changes", [
    {"sensor__seed": 1},
    {"sensor__seed": 4},
    {"friction__Fc": 3.0, "friction__Fs": 10.0},
    {"friction__Fc": 5.0, "friction__Fs": 16.0, "control__K": 24.0},
    {"plant__k": 1.15e5},
    {"plant__m": 0.12},
    {"impact__r": 0.8},
    {"sensor__noise_std": 4e-6},
    {"plant__x_max": 6.5e-3, "target__x_open": 6.25e-3},
    {"coil__V": 14.0, "coil__R": 0.6},
    {"target__stop": "closed"},
])
def test_bench_soft_landing_on_other_valves(changes):
    p = variant(**changes)
    r = digital_keyon(p, p["control.K"], landing="soft", keep_trajectory=False)
    s = r.landing
    assert r.caught and s.soft, s.binding
    assert s.v_contact <= p["landing.v_target"] and s.max_rebound <= 5e-6


def test_bench_at_12_A_names_the_holding_current():
    r = digital_keyon(variant(magnet__Imax=12.0), 22.0, landing="soft", keep_trajectory=False)
    s = r.landing
    assert not s.feasible and not s.soft
    assert "holding current" in s.binding and "11.50 A" in s.binding


def test_bench_with_an_ideal_chain_lands_as_softly():
    # no noise, lag or coil dynamics, 70 us samples: the planned approach still lands
    p = preset()
    r = digital_keyon(p, 22.0, landing="soft", chain=DigitalChain.ideal(7e-5, p),
                      keep_trajectory=False)
    assert r.landing.soft and r.landing.v_contact <= 0.1
    assert np.isfinite(r.landing.t_landing)
