"""Scenario detection on valves other than the preset, against brute force.

Each valve is analysed by the return map (branch, landmarks, regions) and,
independently, classified gain by gain by simulation alone
(:func:`emva.bifurcation.brute.classify_gain`). Away from the landmarks
(where transients outlive any horizon) every settled gain must fall in the
region the analysis names for it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from emva import load_params
from emva.bifurcation import OrbitOptions, analyse_orbits
from emva.bifurcation.brute import classify_gain
from emva.bifurcation.scenario import REGION_NAMES
from emva.cli import main

LIGHT = OrbitOptions(separatrix_points=4, describing_points=4, equilibrium_checks=1)
MARGIN = 0.3  # N: gains this close to a landmark are not judged by brute force

# valves of the issue (each failed before: a traceback, a gain the user never gave,
# a false fold, regions contradicting the landmarks, no sliding) and other valves
VALVES = {
    "no viscous damping": {"friction.b": 0.0},
    "little viscous damping": {"friction.b": 0.5},
    "no friction": {"friction.Fc": 0.0, "friction.Fs": 0.0},
    "no Stribeck dip": {"friction.Fc": 13.9},
    "thin Stribeck layer": {"friction.vs": 1e-5},
    "low current limit": {"magnet.Imax": 8.0, "control.catch_current": 8.0},
    "stiffer spring": {"plant.k": 1.6e5},
    "lighter armature, more damping": {"plant.m": 0.08, "friction.b": 15.0},
    "narrow stops": {"plant.x_min": 1.0e-3, "plant.x_max": 6.0e-3,
                     "target.x_open": 5.8e-3, "target.x_closed": 1.2e-3, "target.rx": 0.15e-3},
    "soft impacts, low Fs": {"impact.r": 0.2, "friction.Fs": 9.0},
}


def _analysis(name):
    return analyse_orbits(load_params().replace(VALVES[name]), LIGHT)


@pytest.fixture(scope="module", params=sorted(VALVES))
def valve(request):
    return request.param, _analysis(request.param)


def _region_at(regions, K):
    return next(r for r in regions if r.interval[0] <= K < r.interval[1])


def test_regions_tile_the_range_and_end_on_landmarks(valve):
    _name, orb = valve
    regions = orb.regions
    assert regions[0].interval[0] == 0.0 and regions[-1].interval[1] == 30.0
    for a, b in zip(regions, regions[1:], strict=False):
        assert a.interval[1] == b.interval[0] and a.name != b.name
        # every inner boundary is a located landmark, at its K
        lm = orb.landmarks[a.upper]
        assert lm.K == a.interval[1] and lm.interval[0] <= lm.K <= lm.interval[1]
    names = {v[0] for v in REGION_NAMES.values()}
    assert all(r.name in names for r in regions)
    for lm in orb.landmarks.values():
        if lm.K is None:
            assert lm.to_dict()["absent"]  # an absent landmark says why


def test_regions_agree_with_brute_force(valve):
    name, orb = valve
    marks = [lm.K for lm in orb.landmarks.values() if lm.K is not None]
    marks += [r.interval[0] for r in orb.regions]
    judged = 0
    for K in np.linspace(0.25, 29.75, 19):
        if any(abs(K - m) < MARGIN for m in marks):
            continue
        cell = classify_gain(orb.params, float(K))
        if not cell.settled:
            continue
        judged += 1
        assert cell.region == _region_at(orb.regions, K).name, (name, K, cell.to_dict())
    assert judged >= 10


def test_degenerate_valves_have_the_expected_scenarios():
    b0 = _analysis("no viscous damping")
    # no stable cycle: above the grazing of the unstable cycle (near Fc) orbits from a
    # stop keep impacting beside the stable set; no target entry without impacts
    assert [r.name for r in b0.regions] == ["I", "I+IV", "IV"]
    assert b0.landmarks["grazing"].K == pytest.approx(4.0, abs=0.05)
    assert b0.landmarks["target_entry"].K is None
    little = _analysis("little viscous damping")
    # a narrow stable cycle: born at a fold near 4.1 N, it grazes a stop near 5 N while
    # the set is still stable (missed before: no start gain fell inside its range)
    assert [r.name for r in little.regions] == ["I", "II", "I+IV", "IV"]
    assert 4.0 < little.landmarks["fold"].K < little.landmarks["grazing"].K < 5.2
    free = _analysis("no friction")
    assert [r.name for r in free.regions] == ["III", "IV"]
    assert free.scenario.branch.birth == "x0"
    flat = _analysis("no Stribeck dip")
    # before: a fold at 13.897 N (the branch crossed x0) and a region II [13.897, 13.9)
    assert flat.landmarks["fold"].K is None
    assert [r.name for r in flat.regions] == ["I", "III"]
    assert flat.regions[1].interval[0] == pytest.approx(13.9, abs=1e-4)
    thin = _analysis("thin Stribeck layer")
    # before: the only region was "I [0, 30]" next to a grazing at 19.48 N
    assert [r.name for r in thin.regions] == ["I", "II", "III", "IV"]
    assert thin.scenario.branch.birth == "edge"
    assert thin.regions[1].lower == "sliding"
    assert thin.landmarks["sliding"].K == pytest.approx(4.45, abs=0.05)
    low = _analysis("low current limit")
    # before: "needs the fold and the Hopf point"
    assert low.landmarks["sliding"].K == pytest.approx(4.664, abs=2e-3)
    assert low.landmarks["hopf"].K is None
    assert [r.name for r in low.regions] == ["I", "II"]


@pytest.mark.parametrize("argv", [
    ["bifurcation", "--no-sweep", "--json", "--workers", "1", "--set", "friction.b=0"],
    ["bifurcation", "--no-sweep", "--json", "--workers", "1", "--set", "friction.Fc=0",
     "--set", "friction.Fs=0"],
    ["portrait", "--K", "10", "--json", "--set", "friction.b=0"],
    # before: OverflowError in the separatrix's Stribeck term
    ["portrait", "--K", "4.5", "--json", "--set", "friction.vs=1e-5"],
])
def test_degenerate_valves_exit_zero(argv, capsys):
    # before: ZeroDivisionError in the describing function; "control.K = -1e-05"
    assert main(argv) == 0
    json.loads(capsys.readouterr().out)


def _random_valves(n: int, seed: int = 7):
    rng = np.random.default_rng(seed)
    base = load_params()
    for _ in range(n):
        fs = rng.uniform(0, 25)
        over = {"friction.Fs": fs, "friction.Fc": rng.uniform(0, 1) * fs,
                "friction.b": rng.uniform(0, 20), "friction.vs": 10 ** rng.uniform(-5, -1),
                "plant.k": rng.uniform(5e4, 2e5), "plant.m": rng.uniform(0.05, 0.3),
                "magnet.Imax": rng.uniform(4, 25), "impact.r": rng.uniform(0, 0.95)}
        over["control.catch_current"] = min(base["control.catch_current"],
                                            over["magnet.Imax"])
        yield over


@pytest.mark.slow
@pytest.mark.parametrize("over", list(_random_valves(14)))
def test_random_valves_agree_with_brute_force(over):
    # friction, damping, Stribeck layer, spring, mass, current limit and restitution
    # all drawn at random: the scenario is read, never assumed
    orb = analyse_orbits(load_params().replace(over), LIGHT)
    marks = [lm.K for lm in orb.landmarks.values() if lm.K is not None]
    marks += [r.interval[0] for r in orb.regions]
    for K in np.linspace(0.25, 29.75, 25):
        if any(abs(K - m) < MARGIN for m in marks):
            continue
        cell = classify_gain(orb.params, float(K))
        if cell.settled:
            assert cell.region == _region_at(orb.regions, K).name, (over, K, cell.to_dict())
