"""Random valid valves end at the physics' answer, not at a limit of the run.

Parameter sets drawn within the schema's ranges (log-uniform over each
range, the stops, target and static friction made consistent) run through
``emva.simulate`` and ``emva.keyon``: for ``r < 1`` neither ends at
``max_steps``, ``max_events`` or a step-size underflow, the state stays
within the stroke and nothing is NaN. ``benchmarks/random_valves.py`` runs
the same draw over thousands of sets.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import emva
from emva.errors import EmvaInputError
from emva.params import SCHEMA

PROPERTY = settings(derandomize=True, database=None, deadline=None, max_examples=12)
LIMITS = {"max_steps", "max_events", "step_size_underflow"}
DRAWN = ("plant", "friction", "impact", "magnet", "control")


def log_uniform(u: float, lo: float, hi: float) -> float:
    if lo <= 0.0:  # a range from 0: uniform over the first decade, log above
        lo = hi * 1e-6
    value = math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
    return min(max(value, lo), hi)  # not past a bound by rounding


@st.composite
def valves(draw: st.DrawFn) -> emva.Params:
    unit = st.floats(0.0, 1.0)
    raw: dict[str, dict] = {}
    for section in DRAWN:
        raw[section] = {key.name: log_uniform(draw(unit), key.lo, key.hi)
                        for key in SCHEMA[section]
                        if key.kind is float and key.lo is not None and key.hi is not None}
    p, f, c = raw["plant"], raw["friction"], raw["control"]
    p["xM"] = log_uniform(draw(unit), 1e-4, SCHEMA["plant"][2].hi)  # a stroke above 1 um
    p["x_min"] = p["xM"] * (0.01 + 0.48 * draw(unit))  # x0 = xM / 2 between the stops
    p["x_max"] = p["xM"] * (0.51 + 0.48 * draw(unit))
    f["Fs"] = min(f["Fc"] * (1.0 + 3.0 * draw(unit)), 1e4)
    f["Fc"] = min(f["Fc"], f["Fs"])
    raw["impact"]["r"] = 0.999 * draw(unit)
    raw["magnet"]["law"] = "inverse_square"
    c["law"] = draw(st.sampled_from(["paper", "energy"]))
    c["kickoff_direction"] = draw(st.sampled_from(["open", "closed"]))
    c["kickoff_pulses"] = draw(st.sampled_from([1, 2]))
    # the coil's bands below the current limit; a coil for a smaller current has more
    # turns, its inductance growing as 1 / Imax^2 at equal ampere-turns (so the current
    # still takes over 1 us to cross the band, the schema's bound)
    imax = raw["magnet"]["Imax"]
    turns2 = max(1.0, 18.0 / imax) ** 2
    raw["coil"] = {"band": 0.05 * imax, "outer_band": 0.1 * imax,
                   "L_leak": min(0.2e-3 * turns2, 10.0), "L_c": min(2e-6 * turns2, 1.0)}
    span = p["x_max"] - p["x_min"]
    raw["target"] = {"x_open": p["x_max"] - 0.2 * span * draw(unit),
                     "x_closed": p["x_min"] + 0.2 * span * draw(unit),
                     "rx": span * (0.01 + 0.3 * draw(unit))}
    try:
        return emva.params.validate(raw)
    except EmvaInputError as err:
        raise AssertionError(str(err)) from None


@settings(PROPERTY)
@given(params=valves(), where=st.floats(0.0, 1.0), v_init=st.floats(-5.0, 5.0),
       kick=st.booleans(), gain=st.floats(0.0, 1.0))
def test_random_valves_end_within_the_stroke_without_a_run_limit(
        params: emva.Params, where: float, v_init: float, kick: bool, gain: float) -> None:
    lo, hi = params["plant.x_min"], params["plant.x_max"]
    law = emva.KeyOnLaw.from_params(params, kickoff=kick)
    runs = {
        "simulate": emva.simulate(params, law, x_init=lo + where * (hi - lo), v_init=v_init,
                                  t_end=0.05),
        "keyon": emva.keyon(params, log_uniform(gain, 1e-3, 1e4), catch=True).trajectory,
    }
    for name, traj in runs.items():
        assert traj.status not in LIMITS, (name, traj.status)
        final = np.array([traj.final["t"], traj.final["x"], traj.final["v"]])
        assert np.all(np.isfinite(final)), name
        assert lo <= traj.final["x"] <= hi, name
        assert np.all((traj.events.x >= lo) & (traj.events.x <= hi)), name
