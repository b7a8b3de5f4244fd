"""Random valid valves that once ended at an event limit instead of the physics' answer.

Case 792 (drawn within the schema's ranges; energy law, Fs = 20 N against a
spring force below 1 N near the closed stop): the decision at ``v = 0`` let
the armature move, the segment's own field turned it back at once, and the
same turning point was logged 199,990 times at t = 0.036434 s until
``max_events``. A direction that reverses at the instant it was decided is
a stick (as on the bench): the armature stays against static friction.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from _support import KICK_T, SIMULATORS, bounce_law, frictionless, run

import emva

DATA = Path(__file__).parent / "data"


def load_case(name: str) -> tuple[emva.Params, dict]:
    case = json.loads((DATA / name).read_text())
    raw = {k: v for k, v in case["params"].items() if k != "meta"}
    return emva.params.validate(raw), case["extra"]


def same_instant_repeats(events: emva.EventLog) -> int:
    return int(np.sum((np.diff(events.t) == 0.0) & (np.diff(events.code) == 0)))


def test_case_792_turning_point_storm_ends_in_a_stick() -> None:
    params, extra = load_case("limit_case_792.json")
    law = emva.KeyOnLaw.from_params(params, kickoff=extra["kick"])
    traj = emva.simulate(params, law, x_init=extra["x_init"], v_init=extra["v_init"],
                         t_end=0.2)
    # got max_events: 199,991 turns at t = 0.036434 s
    assert traj.status == "rest"
    assert same_instant_repeats(traj.events) == 0
    assert len(traj.events) < 100
    stick = traj.events.of_kind("stick")
    assert len(stick) == 1 and stick.t[0] < 0.04
    # stuck where static friction holds the spring: |k (x - x0)| < Fs
    x = traj.final["x"]
    assert abs(params["plant.k"] * (x - params.x0)) < params["friction.Fs"]
    assert params["plant.x_min"] <= x <= params["plant.x_max"]


@pytest.mark.parametrize(("name", "key"), [
    ("limit_case_254.json", "plant.m"),  # m = 0.1 g, k = 2e8 N/m, vs = 2.2 um/s: underflow at 1 us
    ("limit_case_804.json", "plant.m"),  # m = 0.1 g, b = 5.3e4 N s/m: millions of steps in 0.13 ms
    # a stroke of 1.9 nm, vs = 3.2 um/s, r = 1: 200,000 impacts in 62 us
    ("limit_case_1198.json", "friction.vs"),
    # m = 0.42 g, a 0.2 mm stroke, r = 0.966: 100,000 impacts during the key-on
    ("limit_case_934.json", "plant.m"),
])
def test_sets_beyond_the_physical_bounds_are_refused_naming_the_key(name: str, key: str) -> None:
    # each once ran into a step or event limit; the schema's physical bounds
    # (documented in docs/parameters.md) now refuse them before any work
    with pytest.raises(emva.ParameterError) as err:
        load_case(name)
    assert key in str(err.value) and "\n" not in str(err.value)


def test_a_stroke_below_a_micrometre_is_refused() -> None:
    from _support import preset

    p = preset()
    with pytest.raises(emva.ParameterError, match="plant.x_max - plant.x_min"):
        p.replace({"plant.x_max": p["plant.x_min"] + 5e-7})


@pytest.mark.parametrize("sim", SIMULATORS)
def test_accumulation_under_friction_is_summed_long_before_zeno_v(sim: str) -> None:
    # The coil pulse holds the armature on the open stop with a net force F; Coulomb
    # friction Fc = F / 10 slows every flight off the stop (a1 = (F + Fc) / m) more
    # than it slows its return (a2 = (F - Fc) / m), so successive impact speeds shrink
    # by rho = r sqrt(a2 / a1), not r. The accumulation is summed as soon as the
    # impacts show that series, whatever r < 1 is (r = 0.95: some 90 impacts before
    # the rebound speed falls below zeno_v).
    r = 0.95
    p = frictionless(impact__r=r)
    net = (-p["plant.k"] * (p["plant.x_max"] - p.x0)
           + p["magnet.a"] * p["magnet.Imax"] ** 2
           / (p["plant.xM"] - p["plant.x_max"] + p["magnet.g0"]) ** 2)
    fc = 0.1 * net
    p = p.replace({"friction.Fc": fc, "friction.Fs": fc})
    # released near the stop, where the coil force beats static friction
    traj = run(sim, p, bounce_law(), x_init=p["plant.x_max"] - 2e-4, t_end=KICK_T - 1e-3)
    assert traj.status == "held"
    impacts = traj.events.of_kind("impact")
    a1, a2 = (net + fc) / p["plant.m"], (net - fc) / p["plant.m"]
    rho = r * math.sqrt(a2 / a1)
    # the force varies with x over the first, higher flights; near the stop the
    # ratio is rho
    ratios = impacts.v[1:] / impacts.v[:-1]
    np.testing.assert_allclose(ratios, rho, rtol=2e-2)
    np.testing.assert_allclose(ratios[-2:], rho, rtol=1e-4)
    n_zeno = math.log(emva.SimulationOptions().zeno_v / impacts.v[0]) / math.log(rho)
    assert 3 <= len(impacts) < n_zeno / 2
    rest = traj.events.of_kind("rest_on_stop")
    assert len(rest) == 1 and rest.x[0] == p["plant.x_max"]
    w = r * impacts.v[-1]  # last rebound: out at w, back at w sqrt(a2 / a1)
    flight = w / a1 + w * math.sqrt(a2 / a1) / a2
    remaining = flight / (1.0 - rho)
    assert rest.t[0] == pytest.approx(impacts.t[-1] + remaining, rel=0, abs=1e-3 * remaining)
    assert traj.final["x"] == p["plant.x_max"] and traj.final["v"] == 0.0
    assert same_instant_repeats(traj.events) == 0


def test_case_1613_saturation_is_checked_at_the_impact_not_beyond_the_stop() -> None:
    # r = 1, no Coulomb friction, a kick-off pulse saturated by a coil bound with g0 = 0
    # (a pole at zero gap). A step ending beyond the closed stop saw the bound at a
    # negative gap, small again past the pole, and missed the end of saturation just
    # before the impact: the bound, 1e8 N at the stop, was applied into it and every
    # impact gained energy. The surface is now checked at the impact instant.
    params, extra = load_case("limit_case_1613.json")
    law = emva.KeyOnLaw.from_params(params, kickoff=extra["kick"])
    traj = emva.simulate(params, law, x_init=extra["x_init"], v_init=extra["v_init"],
                         t_end=0.2)
    # got max_events: 200,000 events, the impact speed grown to 70,248 m/s by t = 3.2 ms
    assert traj.status == "completed"
    impacts = traj.events.of_kind("impact")
    # the force depends on x alone and the damping b > 0 only removes energy: no impact
    # is faster than the first one (5.31 m/s), and they slow down
    assert np.max(np.abs(impacts.v)) <= abs(impacts.v[0]) * (1 + 1e-9)
    assert np.abs(impacts.v[-1]) < 0.5 * np.abs(impacts.v[0])
    assert len(traj.events) < 5_000
    assert same_instant_repeats(traj.events) == 0
    assert params["plant.x_min"] <= traj.final["x"] <= params["plant.x_max"]


def test_case_934_at_the_mass_bound_rests_where_static_friction_holds_the_spring() -> None:
    # The drawn set (m = 0.42 g) is refused above; the same valve at the 1 g bound: the
    # two-pulse kick-off throws it against the stops (r = 0.966, about 80 impacts at
    # 15 m/s and less), then it swings freely and sticks near x0.
    case = json.loads((DATA / "limit_case_934.json").read_text())
    raw = {k: v for k, v in case["params"].items() if k != "meta"}
    raw["plant"]["m"] = 1e-3
    raw["target"]["rv"] = 1e-3  # drawn at 0.27 mm/s, below the velocity radius's bound
    params = emva.params.validate(raw)
    traj = emva.keyon(params, case["extra"]["K"], catch=case["extra"]["catch"]).trajectory
    # got max_events at m = 0.42 g: 100,000 impacts during the key-on
    assert traj.status == "rest"
    assert traj.events.kind[-1] == "stick"
    x = traj.final["x"]
    assert abs(params["plant.k"] * (x - params.x0)) <= params["friction.Fs"]
    assert 10 < len(traj.events.of_kind("impact")) < 1_000
    assert same_instant_repeats(traj.events) == 0
