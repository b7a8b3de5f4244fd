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
from _support import KICK_T, SIMULATORS, bounce_law, frictionless, run, variant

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


# -- random valid valves of the schema that once ended at a limit: set N of seed 1 of
# benchmarks/random_valves.py as it was drawn then (written out in full here: a bound
# added later may renumber the draw) -----------------------------------------------------

#: set 3171: energy law with a dead zone eps = 1.9 mm/s, braking outside it (E > E*)
#: while the spring pushes the speed out inside it
SET_3171 = {
    "plant": {"m": 0.028381321955531745, "k": 8690.910146875129, "xM": 0.020406567721835207,
              "x_min": 0.002293405751760383, "x_max": 0.01597925544987843},
    "friction": {"Fc": 0.36036641725107094, "Fs": 1.0782048057632374,
                 "vs": 0.2754037167298851, "delta": 1.6485370660194958,
                 "b": 61.5622835179953},
    "impact": {"r": 0.518257320724614},
    "magnet": {"a": 0.0005790095823308314, "g0": 0.009662516933879359,
               "Imax": 66.63309657794504, "law": "inverse_square"},
    "control": {"K": 3300.6634459002285, "eps": 0.0019351713631841462,
                "kickoff_time": 5.4191537176333615e-06, "kickoff_force": 0.12138186953862559,
                "catch_current": 0.034104986143025234, "law": "energy",
                "kickoff_direction": "open", "kickoff_pulses": 2},
    "target": {"x_open": 0.014849043567685878, "x_closed": 0.002916643325740067,
               "rx": 0.003960690525924047},
}
START_3171 = {"x_init": 0.004062909443361201, "v_init": 1.1522809719865321}

#: set 912: energy law, dead zone 15 um/s, K = 4 kN against a spring force of 0.03 N
SET_912 = {
    "plant": {"m": 0.06953444978885137, "k": 117.75902704552567, "xM": 0.00047389748699155497,
              "x_min": 1.1634456350932599e-05, "x_max": 0.0003146814312921741},
    "friction": {"Fc": 0.017387375238894835, "Fs": 0.018551414926797242,
                 "vs": 0.039876425038923094, "delta": 0.24924889068367093,
                 "b": 0.0029326508687737246},
    "impact": {"r": 0.5997374511349393},
    "magnet": {"a": 5.260010581076463e-05, "g0": 1.1791063049148768e-06,
               "Imax": 0.9181059154237763, "law": "inverse_square"},
    "control": {"K": 0.10543631735110004, "eps": 1.5312953694885873e-05,
                "kickoff_time": 0.13536910197423788, "kickoff_force": 227.16451106462864,
                "catch_current": 123.77814221155066, "law": "energy",
                "kickoff_direction": "closed", "kickoff_pulses": 1},
    "target": {"x_open": 0.000270946540632503, "x_closed": 1.2542698014058649e-05,
               "rx": 5.163868259188562e-05},
}
GAIN_912 = 4043.200386798091


def _slide_friction(p: emva.Params) -> float:
    """Stribeck friction at the dead-zone speed ``eps``."""
    eps, vs = p["control.eps"], p["friction.vs"]
    return (p["friction.Fc"] + (p["friction.Fs"] - p["friction.Fc"])
            * math.exp(-(eps / vs) ** p["friction.delta"]) + p["friction.b"] * eps)


def test_set_3171_slides_on_the_dead_zone_boundary_until_the_energy_reaches_e_star() -> None:
    # got max_events: 200,000 events by t = 0.108 s, a dead-zone exit and a turning
    # point (or an entry) every 1.07 us: the braking force outside the dead zone turned
    # the speed back at once, the spring inside pushed it out again. Both fields point
    # at |v| = eps: a Filippov slide at v = eps under the equivalent control
    # u = k (x - x0) + Ff(eps), until E = m eps^2 / 2 + k (x - x0)^2 / 2 falls to E*.
    p = emva.params.validate(SET_3171)
    law = emva.KeyOnLaw.from_params(p, kickoff=False)
    traj = emva.simulate(p, law, **START_3171, t_end=0.2, t_eval=2001)
    assert traj.status == "completed"
    assert len(traj.events) < 20 and same_instant_repeats(traj.events) == 0
    eps, k, m, x0 = p["control.eps"], p["plant.k"], p["plant.m"], p.x0
    kinds = list(traj.events.kind)
    i = kinds.index("deadzone_slide")
    t1, x1 = traj.events.t[i], traj.events.x[i]
    assert traj.events.v[i] == eps
    # E* = k (x_max - x0)^2 / 2 (the open stop), reached at x2 < x0
    x2 = x0 - math.sqrt((p["plant.x_max"] - x0) ** 2 - m * eps**2 / k)
    assert kinds[i + 1:i + 3] == ["deadzone_out", "energy_switch"]
    assert traj.events.x[i + 1] == pytest.approx(x2, rel=1e-9)
    assert traj.events.t[i + 1] == pytest.approx(t1 + (x2 - x1) / eps, rel=1e-9)
    on = (traj.t > t1) & (traj.t < traj.events.t[i + 1])
    assert on.sum() > 1000
    np.testing.assert_allclose(traj.v[on], eps, rtol=1e-12)
    np.testing.assert_allclose(traj.u[on], k * (traj.x[on] - x0) + _slide_friction(p),
                               rtol=1e-9)


@pytest.mark.parametrize("fc", [50.5, 51.5, 52.5])
def test_a_dead_zone_slide_ends_where_the_spring_stops_pushing_the_speed_out(fc: float) -> None:
    # set 3171 with Coulomb friction near k (x0 - x): the slide at v = eps ends, before
    # E reaches E*, where the spring no longer beats friction, k (x0 - x) = Ff(eps),
    # and the armature moves on inside the dead zone
    p = emva.params.validate(SET_3171).replace({"friction.Fc": fc, "friction.Fs": fc})
    law = emva.KeyOnLaw.from_params(p, kickoff=False)
    traj = emva.simulate(p, law, **START_3171, t_end=0.2)
    ev = traj.events
    assert list(ev.kind) == ["start", "deadzone_slide", "deadzone_in"]
    eps = p["control.eps"]
    x2 = p.x0 - _slide_friction(p) / p["plant.k"]
    assert ev.x[2] == pytest.approx(x2, rel=1e-12)
    assert ev.t[2] == pytest.approx(ev.t[1] + (x2 - ev.x[1]) / eps, rel=1e-9)


def test_set_912_key_on_slides_on_the_dead_zone_boundary_to_t_end() -> None:
    # got max_events at t = 0.193 s: 200,000 dead-zone crossings after the kick-off.
    # After the kick-off the armature leaves the closed stop and slides at v = eps
    # (K = 4 kN brakes outside the dead zone, the spring pushes inside it); the spring
    # beats friction all the way to t_end, so the key-on ends moving at v = eps.
    p = emva.params.validate(SET_912)
    traj = emva.keyon(p, GAIN_912, catch=True).trajectory
    assert traj.status == "completed"
    slide = traj.events.of_kind("deadzone_slide")
    assert len(slide) == 1 and len(traj.events) < 20
    eps = p["control.eps"]
    assert traj.final["v"] == eps
    t_end = traj.final["t"]
    assert traj.final["x"] == pytest.approx(slide.x[0] + eps * (t_end - slide.t[0]), rel=1e-9)
    assert p["plant.k"] * (p.x0 - traj.final["x"]) > _slide_friction(p)


#: set 2502: a 1.8 um stroke, k = 1.1e7 N/m; the catching coil at Imax pulls with
#: about 1e11 N at the open stop
SET_2502 = {
    "plant": {"m": 0.004472479710341443, "k": 11402654.860874299, "xM": 2.6921890594698543e-06,
              "x_min": 6.068131189123489e-07, "x_max": 2.4172304261711108e-06},
    "friction": {"Fc": 0.02228248723243818, "Fs": 0.04721146889928641,
                 "vs": 0.00023256311184656156, "delta": 2.2257375731400297,
                 "b": 0.006479485549469806},
    "impact": {"r": 0.0900589640034749},
    "magnet": {"a": 0.0030324334484537014, "g0": 1.3863247818602022e-07,
               "Imax": 2.560364379343333, "law": "inverse_square"},
    "control": {"K": 0.5251060741522263, "eps": 0.004048751483513586,
                "kickoff_time": 2.830246326223621e-06, "kickoff_force": 792.4944287916264,
                "catch_current": 98.53347207662739, "law": "paper",
                "kickoff_direction": "closed", "kickoff_pulses": 1},
    "target": {"x_open": 2.24389508445545e-06, "x_closed": 6.468863774852863e-07,
               "rx": 2.888125088014335e-08},
}
#: set 3810: vs = 11 um/s (near the 10 um/s bound), energy law, a catch force of 1e11 N
SET_3810 = {
    "plant": {"m": 0.0032521785460808785, "k": 4889.57460684616, "xM": 0.00021196534333339098,
              "x_min": 3.292978444987698e-05, "x_max": 0.00016640281919731438},
    "friction": {"Fc": 0.06209497754776167, "Fs": 0.14572391451266448,
                 "vs": 1.1438535829541886e-05, "delta": 1.0233151243153316,
                 "b": 0.2744345647157318},
    "impact": {"r": 0.1374842513022131},
    "magnet": {"a": 0.3844038167346999, "g0": 0.00012282975300778481,
               "Imax": 349.0490486717514, "law": "inverse_square"},
    "control": {"K": 1.5654321024848876, "eps": 9.663791102342383,
                "kickoff_time": 0.0032484942498640142, "kickoff_force": 4.991631980454563,
                "catch_current": 112.56827123738579, "law": "energy",
                "kickoff_direction": "open", "kickoff_pulses": 1},
    "target": {"x_open": 0.0001517782379107702, "x_closed": 5.4437416259211955e-05,
               "rx": 1.257266948562549e-05},
}


@pytest.mark.parametrize(("raw", "gain"), [
    # got step_size_underflow at t = 37.263 us, right after the target entry (5 events)
    (SET_2502, 5.03486611937977),
    # got step_size_underflow at t = 3.5008 ms, right after the target entry (19 events)
    (SET_3810, 0.0027386037641084),
], ids=["set_2502", "set_3810"])
def test_a_catch_that_reverses_the_motion_within_the_step_floor_ends_held(
        raw: dict, gain: float) -> None:
    # At the target entry the catching coil pulls with ~1e11 N: the armature, still
    # moving away at a few cm/s, turns within 1e-16 s, below the step floor (1e-15 s).
    # Every step crossed the turning point, where the Stribeck term was continued as
    # exp(|v / vs|^delta) (capped at e^50, 1e20 N): the error test failed down to the
    # floor. Its continuation saturated smoothly (bounded), the step passes the turn,
    # which is located inside it; the armature is thrown on the stop and held there.
    p = emva.params.validate(raw)
    res = emva.keyon(p, gain, catch=True)
    traj = res.trajectory
    assert traj.status == "held"
    entry = traj.events.of_kind("target_entry")
    turn = traj.events.of_kind("turn")
    assert len(entry) == 1 and turn.t[turn.t >= entry.t[0]][0] - entry.t[0] < 1e-12
    assert traj.final["x"] == p["plant.x_max"] and traj.final["v"] == 0.0
    assert traj.events.kind[-1] == "rest_on_stop"
    assert same_instant_repeats(traj.events) == 0


@pytest.mark.parametrize("delta", [0.1, 0.5, 1.0, 2.2, 6.0, 10.0])
@pytest.mark.parametrize("s", [1, -1])
def test_the_stribeck_term_past_the_turn_is_bounded_and_smooth(delta: float, s: int) -> None:
    from emva._kernel import STRIBECK_PAST_TURN, friction_moving

    p = variant(friction__Fc=0.4, friction__Fs=1.0, friction__vs=1e-3, friction__b=0.0,
                friction__delta=delta)
    P = emva.Plant.from_params(p).P
    vs, fc, fs = 1e-3, 0.4, 1.0
    w = np.concatenate([-np.logspace(-9, 3, 200), np.logspace(-9, 3, 200)])
    f = np.array([s * friction_moving(P, s, s * wi) for wi in w])  # the magnitude along s
    ahead = w > 0
    q = np.abs(w / vs) ** delta
    # moving: the Stribeck curve
    np.testing.assert_allclose(f[ahead], fc + (fs - fc) * np.exp(-q[ahead]), rtol=1e-12)
    # past the turn: its continuation exp(q), the same while it is moderate ...
    near = ~ahead & (q < math.log(18.0))
    np.testing.assert_allclose(f[near], fc + (fs - fc) * np.exp(q[near]), rtol=1e-4)
    # ... and bounded far beyond (it once reached e^50 (Fs - Fc))
    assert np.all(f <= fc + (1.0 + STRIBECK_PAST_TURN) * (fs - fc)) and np.all(f >= fc)
    far = ~ahead & (q > 20.0)
    np.testing.assert_allclose(f[far], fc + (1.0 + STRIBECK_PAST_TURN) * (fs - fc), rtol=1e-12)
    # continuous at the turn, and with its slope for delta >= 1 (where it has one)
    h = 1e-9 * vs
    left, mid, right = (s * friction_moving(P, s, s * d) for d in (-h, 0.0, h))
    assert mid == fs and abs(right - left) <= 2.0 * (fs - fc) * (h / vs) ** min(delta, 1.0) * 1.01
    if delta >= 1.0:
        assert (mid - left) == pytest.approx(right - mid, rel=1e-6, abs=1e-15)


#: set 4472: a 1.5 um stroke, k = 2.2e7 N/m, and a key-on gain of 1.3 kN
SET_4472 = {
    "plant": {"m": 0.0011242937299805159, "k": 21869034.699488375, "xM": 2.626051239600112e-06,
              "x_min": 7.083948485020307e-07, "x_max": 2.2469265821434994e-06},
    "friction": {"Fc": 0.8545899733681931, "Fs": 2.759810204940157, "vs": 29.056401635034153,
                 "delta": 2.9366816463701366, "b": 9.222927436620154},
    "impact": {"r": 0.3463651550522522},
    "magnet": {"a": 0.010329981073663282, "g0": 4.085640880844891e-07,
               "Imax": 159.36392742846348, "law": "inverse_square"},
    "control": {"K": 0.016041526630500652, "eps": 0.00039213409788703635,
                "kickoff_time": 2.2839306025939635e-05, "kickoff_force": 32.08629596108804,
                "catch_current": 0.01603810357647625, "law": "paper",
                "kickoff_direction": "closed", "kickoff_pulses": 1},
    "target": {"x_open": 2.160169259103293e-06, "x_closed": 9.057548855062074e-07,
               "rx": 3.1318239379989324e-07},
}
GAIN_4472 = 1308.5718012986415


def test_set_4472_a_stop_to_stop_limit_cycle_completes_at_t_end() -> None:
    # got max_events at t = 0.227 s of 0.25 s: 200,000 events. K sgn(v) = 1.3 kN drives
    # the armature from stop to stop (2.0 m/s at every impact, one impact each 1.14 us,
    # r = 0.35): a limit cycle that never reaches the target, not an accumulation. The
    # event log grows for its steady rate and the key-on ends at t_end.
    from emva.simulate import EVENTS_FIRST

    p = emva.params.validate(SET_4472)
    traj = emva.keyon(p, GAIN_4472, catch=True).trajectory
    assert traj.status == "completed"
    assert traj.final["t"] == pytest.approx(2.0 * p["target.t_max"] + 0.05)
    impacts = traj.events.of_kind("impact")
    assert len(traj.events) > EVENTS_FIRST
    late = impacts.t > 1e-3
    # stop to stop, at speeds that repeat: the cycle's fixed point
    assert np.all(np.diff(np.sign(impacts.v[late])) != 0)
    up, down = impacts.v[late][impacts.v[late] > 0], impacts.v[late][impacts.v[late] < 0]
    np.testing.assert_allclose(up, up[-1], rtol=1e-9)
    np.testing.assert_allclose(down, down[-1], rtol=1e-9)
    assert same_instant_repeats(traj.events) == 0
    # a bound given explicitly is kept
    bounded = emva.keyon(p, GAIN_4472, catch=True,
                         options=emva.SimulationOptions(max_events=1000)).trajectory
    assert bounded.status == "max_events" and len(bounded.events) == 1000


def test_the_event_log_grows_for_a_steady_rate_and_not_for_an_accumulation() -> None:
    from emva.simulate import grown_event_count

    steady = np.linspace(0.0, 1.0, 1000)  # 1,000 events per second, 1 s of 3
    need = grown_event_count(steady, 0.0, 3.0, max_steps=10**6)
    assert need == pytest.approx(1.25 * 3000, rel=1e-2)
    assert grown_event_count(steady, 0.0, 1.5, max_steps=10**6) == 2000  # at least twice
    # more events to come than steps allowed: the run could not end anyway
    assert grown_event_count(steady, 0.0, 3.0, max_steps=2500) == 0
    # ever closer in time (a Zeno series, r = 0.99): the rate explodes
    zeno = np.cumsum(0.99 ** np.arange(1000))
    assert grown_event_count(zeno / zeno[-1], 0.0, 3.0, max_steps=10**7) == 0
    # no time passes: an event storm at one instant
    assert grown_event_count(np.full(1000, 0.5), 0.0, 3.0, max_steps=10**7) == 0


def _preloaded_into_the_open_stop(force: float, fc: float, r: float):
    """The preset with Coulomb friction ``fc`` (no Stribeck term, no damping) and its
    spring preloaded with ``force`` into the open stop: ``x0`` beyond ``x_max``, which
    the parameter schema refuses, set on the plant's arrays to test the kernels' rule."""
    import dataclasses

    from emva import _layout

    p = variant(friction__Fc=fc, friction__Fs=fc, friction__b=0.0, impact__r=r)
    plant = emva.Plant.from_params(p)
    P = plant.P.copy()
    P[_layout.P_X0] = p["plant.x_max"] + force / p["plant.k"]
    return p, dataclasses.replace(plant, P=P)


def test_a_control_that_switches_at_each_rebound_ends_held_on_the_ideal_loop() -> None:
    # u = K sgn(v) with the spring's force F into the stop: every flight off the stop
    # is slowed by F - K + Fc, every return sped up by F + K - Fc, so the impact speeds
    # shrink by rho = r sqrt((F + K - Fc) / (F - K + Fc)) (0.71 here, with r = 0.3),
    # the flights by the same ratio. On the stop the Filippov rule takes the control on
    # its branch away from the stop: K - F = 1 N < Fs holds the armature, so the
    # accumulation is summed and ends held.
    force, fc, r = 10.0, 4.0, 0.3
    gain = force + 0.25 * fc
    p, plant = _preloaded_into_the_open_stop(force, fc, r)
    law = emva.KeyOnLaw(K=gain, law="paper", kickoff=None, saturate=False)
    traj = emva.simulate(p, law, x_init=p["plant.x_max"] - 2e-5, t_end=0.02, plant=plant)
    assert traj.status == "held"
    m = p["plant.m"]
    a1, a2 = (force - gain + fc) / m, (force + gain - fc) / m
    rho = r * math.sqrt(a2 / a1)
    impacts = traj.events.of_kind("impact")
    ratios = impacts.v[1:] / impacts.v[:-1]
    # the spring's force varies over the first, higher flights; near the stop: rho
    np.testing.assert_allclose(ratios[-2:], rho, rtol=1e-4)
    n_zeno = math.log(emva.SimulationOptions().zeno_v / impacts.v[0]) / math.log(rho)
    assert 3 <= len(impacts) < n_zeno / 2
    # with only turning points between the impacts, and the flights summed after the last
    kinds = list(traj.events.kind)
    assert kinds[1:] == ["impact", "turn"] * (len(impacts) - 1) + ["impact", "rest_on_stop"]
    w = r * impacts.v[-1]
    flight = w / a1 + w * math.sqrt(a2 / a1) / a2  # out at w, back at w sqrt(a2 / a1)
    rest = traj.events.of_kind("rest_on_stop")  # the flights to come: flight / (1 - rho)
    assert rest.t[0] == pytest.approx(impacts.t[-1] + flight / (1 - rho),
                                      rel=0, abs=1e-3 * flight / (1 - rho))
    assert traj.final["x"] == p["plant.x_max"] and same_instant_repeats(traj.events) == 0


def test_the_bench_holds_its_sampled_force_through_the_rebounds() -> None:
    # The same valve on the bench (ideal chain, 0.1 ms samples): the law reads the
    # estimated speed at the sample instants only, so its force K sgn(v_hat) is held
    # between them and does not switch at the rebounds. Held into the stop (K > 0 from
    # the approach), both the flight off the stop and the return see F + K, friction
    # slowing the one and the other: rho = r sqrt((F + K - Fc) / (F + K + Fc)), and the
    # Filippov rule on the stop takes the held force, whatever the sign of v.
    from emva.digital import DigitalChain, simulate_digital

    force, fc, r = 10.0, 4.0, 0.3
    gain = force + 0.25 * fc
    p, plant = _preloaded_into_the_open_stop(force, fc, r)
    law = emva.KeyOnLaw(K=gain, law="paper", kickoff=None, saturate=False)
    traj = simulate_digital(p, law, chain=DigitalChain.ideal(1e-4, p), plant=plant,
                            x_init=p["plant.x_max"] - 2e-5, t_end=0.02)
    assert traj.status == "held"
    rho = r * math.sqrt((force + gain - fc) / (force + gain + fc))
    impacts = traj.events.of_kind("impact")
    np.testing.assert_allclose((impacts.v[1:] / impacts.v[:-1])[-2:], rho, rtol=1e-4)
    assert traj.events.kind[-1] == "rest_on_stop"
    assert traj.final["x"] == p["plant.x_max"] and same_instant_repeats(traj.events) == 0
