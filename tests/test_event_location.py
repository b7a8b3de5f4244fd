"""Event location corner cases: slow impacts and grazing entries.

An impact at low speed against a stiff spring lasts a few tens of
microseconds, less than one integration step: the step then holds both the
impact and the turning point past the stop. The expected values are closed
forms (frictionless, so energy decides the impact speed) or follow from the
kernel's own event log (a turning point inside the target region means the
region was entered before it). Each case was found by the property tests.

The cases run through both simulators (``SIMULATORS``: the ideal loop and
the virtual bench with the ideal chain). Open loop they meet the same
numbers; under the sampled law ``K sign(v)`` of the grazing case the bench
differs from the ideal loop to first order in the sample period ``Ts`` (the
force acts on the velocity of the previous samples), which its own test
states and checks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _support import ACCURATE, SIMULATORS, TIGHT, preset, run
from reference_sim import simulate_reference

import emva

# Symmetric stroke: x0 = 7.8125 mm, stops at 5.37 mm and 11.72 mm; stiff spring.
SLOW_IMPACT = {
    "plant": {"m": 1.0, "k": 395277.0, "xM": 0.015625, "x_min": 0.00537109375,
              "x_max": 0.01171875},
    "friction": {"Fc": 0.0, "Fs": 0.0, "vs": 1.0, "delta": 1.0, "b": 0.0},
    "impact": {"r": 0.5},
    "magnet": {"law": "inverse_square", "a": 1e-07, "g0": 0.001953125, "Imax": 1.0},
    "control": {"K": 0.0, "catch_current": 1.0},
    "target": {"x_open": 0.011083984375, "x_closed": 0.006005859375, "rx": 0.0003173828125},
}

# Stops symmetric about x0: from rest on one stop the free swing just reaches
# the other; the gain K adds K (x_max - x_min) of energy on the way.
GRAZING = {
    "plant": {"m": 1.0, "k": 23170.0, "xM": 0.015625, "x_min": 0.00390625,
              "x_max": 0.01171875},
    "friction": {"Fc": 0.0, "Fs": 0.0, "vs": 1.0, "delta": 1.0, "b": 0.0},
    "impact": {"r": 0.0},
    "magnet": {"law": "inverse_square", "a": 2.773560258374188e-06, "g0": 0.001953125,
               "Imax": 1.0},
    "control": {"K": 0.0, "catch_current": 1.0},
    "target": {"x_open": 0.0109375, "x_closed": 0.0046875, "rx": 0.000390625},
}


def in_stroke(params: emva.Params, x: np.ndarray) -> bool:
    return bool(np.all((x >= params["plant.x_min"]) & (x <= params["plant.x_max"])))


def test_reference_sees_the_slow_impact() -> None:
    params = emva.params.validate(SLOW_IMPACT)
    ref = simulate_reference(params, emva.OPEN_LOOP, x_init=params["plant.x_max"], t_end=0.0505)
    impacts = ref.of_kind("impact")
    # frictionless: each flight returns at the speed it left, so v_n = v1 r^(n-1)
    v1 = impacts[0].v
    np.testing.assert_allclose([e.v for e in impacts], v1 * 0.5 ** np.arange(len(impacts)),
                               rtol=1e-8)
    assert len(impacts) == 6 and impacts[-1].t == pytest.approx(0.0499379, abs=1e-6)
    assert in_stroke(params, np.array([e.x for e in ref.events]))


@pytest.mark.parametrize("sim", SIMULATORS)
def test_slow_impact_is_not_masked_by_the_turning_point_in_the_same_step(sim: str) -> None:
    params = emva.params.validate(SLOW_IMPACT)
    # frictionless: the geometric sequence holds to the integration accuracy,
    # relative to the (small) kinetic energy of the late impacts
    traj = run(sim, params, emva.OPEN_LOOP, x_init=params["plant.x_max"], t_end=0.0505,
                         t_eval=2001, options=ACCURATE)
    impacts = traj.events.of_kind("impact")
    assert len(impacts) == 6  # got 5: the sixth, at t = 0.049938 s, v = -0.0599 m/s, is missed
    assert impacts.v[-1] == pytest.approx(impacts.v[0] * 0.5**5, rel=1e-6)
    assert in_stroke(params, traj.events.x)  # got a turn at x = x_min - 1.86e-6 m
    assert in_stroke(params, traj.x)


def test_reference_sees_the_grazing_impact() -> None:
    params = emva.params.validate(GRAZING)
    law = emva.KeyOnLaw(K=0.0004, kickoff=None, saturate=False)
    ref = simulate_reference(params, law, x_init=params["plant.x_min"], t_end=0.05)
    impacts = ref.of_kind("impact")
    v_expected = math.sqrt(2.0 * 0.0004 * (params["plant.x_max"] - params["plant.x_min"])
                           / params["plant.m"])  # = 2.5e-3 m/s
    assert impacts[0].x == params["plant.x_max"]
    assert impacts[0].v == pytest.approx(v_expected, rel=1e-6)
    assert in_stroke(params, np.array([e.x for e in ref.events]))


def test_grazing_impact_is_found() -> None:
    params = emva.params.validate(GRAZING)
    law = emva.KeyOnLaw(K=0.0004, kickoff=None, saturate=False)
    # the kinetic energy at the impact is 2e-5 of the spring energy: tight tolerances
    traj = emva.simulate(params, law, x_init=params["plant.x_min"], t_end=0.05, t_eval=2001,
                         options=TIGHT)
    impacts = traj.events.of_kind("impact")
    # energy: m v^2 / 2 = K (x_max - x_min), the spring energy being equal at both stops
    assert impacts.x[0] == params["plant.x_max"]  # got the first impact at x_min
    assert impacts.v[0] == pytest.approx(2.5e-3, rel=1e-6)
    assert in_stroke(params, traj.events.x)  # got a turn at x_max + 3.45e-8 m
    assert in_stroke(params, traj.x)


@pytest.mark.parametrize("sim", SIMULATORS)
def test_target_entry_is_not_later_than_a_turning_point_inside_the_target(sim: str) -> None:
    params = preset()
    target = emva.TargetRegion.from_params(params, "open")
    law = emva.KeyOnLaw.from_params(params).with_gain(16.8)
    traj = run(sim, params, law, t_end=0.2, target=target)
    turns = traj.events.of_kind("turn")
    inside = target.contains(turns.x, np.zeros(len(turns)))
    assert inside.any()
    t_in = turns.t[inside][0]  # 0.12685 s, x = 6.0513 mm, v = 0: inside Omega_o
    assert traj.entry is not None
    assert traj.entry.t <= t_in  # got 0.13453 s, the next swing


@pytest.mark.parametrize("ts", [1e-4, 2e-4])
def test_grazing_impact_is_found_on_the_bench(ts: float) -> None:
    # The sampled law K sign(v_hat) with the plain difference v_hat = (x_k - x_k-1) / Ts:
    # on the bench the impact is still found at x_max and nothing leaves the stroke
    # (before the shared core: no impact at x_max, a turn 3.47e-8 m beyond it).
    params = emva.params.validate(GRAZING)
    law = emva.KeyOnLaw(K=0.0004, kickoff=None, saturate=False)
    traj = run("bench", params, law, ts=ts, x_init=params["plant.x_min"], t_end=0.05,
               t_eval=2001, options=TIGHT)
    impacts = traj.events.of_kind("impact")
    assert impacts.x[0] == params["plant.x_max"]
    assert in_stroke(params, traj.events.x)
    assert in_stroke(params, traj.x)


def test_grazing_impact_speed_on_the_bench_is_first_order_in_the_sample_period() -> None:
    # Expected difference: the sampled force works on a velocity estimate lagging
    # the true one, so the energy brought in, and the impact speed with it,
    # differs from the ideal loop's by c Ts + O(Ts^2): halving Ts halves it.
    params = emva.params.validate(GRAZING)
    law = emva.KeyOnLaw(K=0.0004, kickoff=None, saturate=False)
    v_ideal = 2.5e-3  # closed form, test_grazing_impact_is_found
    diffs = []
    for ts in (5e-5, 1e-4, 2e-4):
        traj = run("bench", params, law, ts=ts, x_init=params["plant.x_min"], t_end=0.05,
                   options=TIGHT)
        diffs.append(traj.events.of_kind("impact").v[0] - v_ideal)
    d1, d2, d4 = diffs
    assert 0.0 < d1 < 0.01 * v_ideal  # 1.5e-6 m/s at Ts = 50 us
    assert d2 / d1 == pytest.approx(2.0, rel=0.05)
    assert d4 / d2 == pytest.approx(2.0, rel=0.05)
