"""The compiled simulator against the plain scipy reference (benchmarks/reference_sim.py).

The reference is first checked on its own against a closed form, then both
simulate the same short closed-loop runs: turning points agree to 1e-7 m.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _support import omega, preset, variant
from reference_sim import simulate_reference, turning_points

import emva


def test_reference_solves_the_coulomb_oscillator() -> None:
    params = variant(friction__Fc=4.0, friction__Fs=4.0, friction__b=0.0)
    x0, k = params.x0, params["plant.k"]
    ref = simulate_reference(params, emva.OPEN_LOOP, x_init=x0 + 1.0e-3 + 3e-6, t_end=0.1)
    t, x = turning_points(ref)
    d = [1.0e-3 + 3e-6]
    while abs(k * d[-1]) > 4.0:
        d.append(-math.copysign(1.0, d[-1]) * (abs(d[-1]) - 8.0 / k))
    np.testing.assert_allclose(x - x0, d[1:], rtol=0, atol=1e-12)
    np.testing.assert_allclose(t, math.pi / omega(params) * np.arange(1, len(d)), atol=1e-12)
    assert ref.status == "rest" and ref.events[-1].kind == "stick"


def compare(traj: emva.Trajectory, ref, tol: float = 1e-7) -> None:
    tc, xc = turning_points(traj.events)
    tr, xr = turning_points(ref)
    assert tc.size == tr.size > 0
    np.testing.assert_allclose(xc, xr, rtol=0, atol=tol)
    np.testing.assert_allclose(tc, tr, rtol=0, atol=1e-6)
    ic = traj.events.of_kind("impact")
    ir = ref.of_kind("impact")
    assert len(ic) == len(ir)
    if len(ir):
        np.testing.assert_allclose(ic.t, [e.t for e in ir], rtol=0, atol=1e-6)
        np.testing.assert_allclose(ic.v, [e.v for e in ir], rtol=1e-5)
    assert traj.status == ref.status


CASES = {
    # the benchmark run, shortened: saturation, many impacts after 80 ms
    "K22-preset-kickoff": (22.0, "preset", {}, 0.12),
    # below grazing: a growing cycle without impacts
    "K17": (17.0, "preset", {}, 0.12),
    # region I: the kick-off motion dies out and the armature sticks
    "K4-sticks": (4.0, "preset", {}, 0.02),
    # region II, between the fold of cycles and the Hopf point
    "K8": (8.0, "preset", {}, 0.05),
    # two kick-off pulses towards the closed stop, no saturation
    "K20-two-pulses": (20.0, emva.Kickoff(1.5e-3, 20.0, "closed", 2), {"saturate": False}, 0.08),
}


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_agrees_with_the_reference(case: str) -> None:
    K, kick, changes, t_end = CASES[case]
    params = preset()
    law = emva.KeyOnLaw.from_params(params).with_gain(K)
    if kick != "preset":
        law = emva.KeyOnLaw(K=K, kickoff=kick, **changes)
    traj = emva.simulate(params, law, t_end=t_end)
    ref = simulate_reference(params, law, t_end=t_end)
    compare(traj, ref)


def test_compiled_agrees_with_the_reference_from_a_stop_with_restitution() -> None:
    params = variant(impact__r=0.8, friction__Fs=6.0)
    law = emva.KeyOnLaw(K=10.0, kickoff=None)
    x = params["plant.x_min"] + 1e-4
    traj = emva.simulate(params, law, x_init=x, v_init=-1.5, t_end=0.05)
    ref = simulate_reference(params, law, x_init=x, v_init=-1.5, t_end=0.05)
    assert len(ref.of_kind("impact")) >= 2
    compare(traj, ref)
