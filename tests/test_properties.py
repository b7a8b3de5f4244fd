"""Property-based tests over random valid parameter sets.

Every run must end with an ``ok`` status, never leave the stroke (samples,
events, final state) and, without control input, never gain energy: the
energy at successive turning points and along the samples does not rise.
Each property holds for both simulators (``SIMULATORS``: the ideal loop and
the virtual bench with the ideal chain).
"""

from __future__ import annotations

import numpy as np
import pytest
from _strategies import initial_state, valid_params
from _support import SIMULATORS, energy, run
from hypothesis import given, settings
from hypothesis import strategies as st

import emva

T_END = 0.05
N_SAMPLES = 501
# Energy may look like it rises by the integration error only: rtol = 1e-8 on
# the state is ~2e-8 on E; samples come from the 4th-order dense output.
E_RTOL = 1e-6
# Derandomized: about 1 % of random sets hit the known missed slow impact
# (tests/test_event_location.py, xfail there); a fixed example set keeps CI
# reproducible. Run with more examples, e.g. a profile with max_examples=3000
# and derandomize=False, to hunt for new failures.
PROPERTY = settings(derandomize=True, database=None)


def assert_in_stroke(params: emva.Params, traj) -> None:
    lo, hi = params["plant.x_min"], params["plant.x_max"]
    assert np.all((traj.x >= lo) & (traj.x <= hi)), "a sample left the stroke"
    ev = traj.events
    assert np.all((ev.x >= lo) & (ev.x <= hi)), "an event left the stroke"
    assert lo <= traj.final["x"] <= hi
    assert np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.v))
    assert np.all(np.diff(ev.t) >= 0.0), "events out of time order"


@pytest.mark.parametrize("sim", SIMULATORS)
@settings(PROPERTY, max_examples=200)
@given(data=st.data())
def test_open_loop_never_gains_energy_nor_leaves_the_stroke(sim: str, data: st.DataObject
                                                             ) -> None:
    params = data.draw(valid_params(), label="params")
    x, v = data.draw(initial_state(params), label="state")
    traj = run(sim, params, emva.OPEN_LOOP, x_init=x, v_init=v, t_end=T_END,
                         t_eval=N_SAMPLES)
    assert traj.ok, traj.status
    assert traj.t.size == N_SAMPLES
    assert_in_stroke(params, traj)

    e_start = float(energy(params, min(max(x, params["plant.x_min"]), params["plant.x_max"]),
                           v))
    scale = E_RTOL * max(e_start, 1e-12)
    turns = traj.events.of_kind("turn", "stick")
    e_turns = energy(params, turns.x, turns.v)
    assert np.all(e_turns <= e_start + scale)
    assert np.all(np.diff(e_turns) <= scale), "energy rose between turning points"
    e_samples = energy(params, traj.x, traj.v)
    assert np.all(np.diff(e_samples) <= scale), "energy rose between samples"
    f = traj.final
    assert energy(params, f["x"], f["v"]) <= e_start + scale


@pytest.mark.parametrize("sim", SIMULATORS)
@settings(PROPERTY, max_examples=150)
@given(data=st.data())
def test_closed_loop_runs_end_ok_inside_the_stroke(sim: str, data: st.DataObject) -> None:
    params = data.draw(valid_params(), label="params")
    x, v = data.draw(initial_state(params), label="state")
    kick = data.draw(st.none() | st.builds(
        emva.Kickoff, st.floats(1e-4, 5e-3), st.floats(0.0, 100.0),
        st.sampled_from(["open", "closed"]), st.sampled_from([1, 2])), label="kickoff")
    law = emva.KeyOnLaw(K=data.draw(st.floats(0.0, 60.0), label="K"), kickoff=kick,
                        saturate=data.draw(st.booleans(), label="saturate"))
    traj = run(sim, params, law, x_init=x, v_init=v, t_end=T_END, t_eval=N_SAMPLES)
    assert traj.ok, traj.status
    assert_in_stroke(params, traj)
    kinds = set(traj.events.kind)
    assert kinds <= {"start", "turn", "stick", "slip", "impact", "rest_on_stop", "leave_stop",
                     "saturate", "unsaturate", "kickoff_end"}
    assert traj.stats["events"] == len(traj.events)
