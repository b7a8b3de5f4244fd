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
from pathlib import Path

import numpy as np
import pytest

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
