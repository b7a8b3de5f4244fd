"""The equilibrium set of u = K sgn(v) (model.md §1, §5; paper Figs. 8, 10, 11).

Released at rest in ``|x - x0| <= (Fs - K) / k`` (no kick-off, bounds not
biting) the armature stays; just outside it moves. For K > Fs the set is
gone and the rest position x0 is the ambiguous (unstable) equilibrium the
kernel contract resolves by the sign of F+ + F- (zero: it stays).
"""

from __future__ import annotations

import numpy as np
import pytest
from _support import preset
from hypothesis import given, settings
from hypothesis import strategies as st

import emva

T_END = 0.02


def law(K: float) -> emva.KeyOnLaw:
    return emva.KeyOnLaw(K=K, kickoff=None)


def half_width(params: emva.Params, K: float) -> float:
    return (params["friction.Fs"] - K) / params["plant.k"]


def test_the_bounds_do_not_bite_near_x0() -> None:
    params = preset()
    lo, hi = emva.Plant.from_params(params).force_bounds(
        params.x0 + np.linspace(-half_width(params, 0.0), half_width(params, 0.0), 5))
    assert np.all(-lo > params["friction.Fs"]) and np.all(hi > params["friction.Fs"])


def assert_stays(params: emva.Params, K: float, x: float) -> None:
    traj = emva.simulate(params, law(K), x_init=x, t_end=T_END, t_eval=11)
    assert traj.status == "rest", (K, x - params.x0)
    assert traj.events.kind == ["start", "stick"]
    assert np.all(traj.x == x) and np.all(traj.v == 0.0)
    assert traj.final == {"t": T_END, "x": x, "v": 0.0}


def assert_moves(params: emva.Params, K: float, x: float, direction: int) -> None:
    traj = emva.simulate(params, law(K), x_init=x, t_end=T_END, t_eval=11)
    assert traj.ok
    assert traj.events.kind[0] == "start" and len(traj.events) >= 2
    first = traj.events.records()[1]  # it may stick again, but later and elsewhere
    assert first["t"] > 0.0 and first["kind"] in ("turn", "stick")
    assert direction * (first["x"] - x) > 0.0  # it moved the predicted way
    assert np.any(traj.x != x)


@pytest.mark.parametrize("K", [0.0, 5.0, 10.0, 13.5])
@pytest.mark.parametrize("fraction", [-1.0, -0.999, -0.5, 0.0, 0.3, 0.999, 1.0])
def test_released_inside_the_equilibrium_set_it_stays(K: float, fraction: float) -> None:
    params = preset()
    # the closed edges |x - x0| = (Fs - K)/k belong to the set; shrink them by
    # a relative 1e-12 so that the rounding of x - x0 cannot push F past Fs
    x = params.x0 + fraction * (1.0 - 1e-12) * half_width(params, K)
    assert_stays(params, K, x)


@pytest.mark.parametrize("K", [0.0, 5.0, 10.0, 13.5])
@pytest.mark.parametrize("side", [-1, 1])
def test_released_just_outside_it_moves_towards_x0(K: float, side: int) -> None:
    params = preset()
    x = params.x0 + side * (1.0 + 1e-6) * half_width(params, K)
    assert_moves(params, K, x, direction=-side)


@settings(max_examples=40)
@given(K=st.floats(0.0, 13.8), fraction=st.floats(-1.0, 1.0),
       outside=st.floats(1e-6, 1.0), side=st.sampled_from([-1, 1]))
def test_equilibrium_set_for_random_gains(K: float, fraction: float, outside: float,
                                          side: int) -> None:
    params = preset()
    w = half_width(params, K)
    assert_stays(params, K, params.x0 + fraction * (1.0 - 1e-12) * w)
    assert_moves(params, K, params.x0 + side * (1.0 + outside) * w, direction=-side)


def test_the_set_collapses_at_K_equal_Fs() -> None:
    params = preset()
    K = params["friction.Fs"]
    assert_stays(params, K, params.x0)
    assert_moves(params, K, params.x0 + 1e-9, direction=-1)
    assert_moves(params, K, params.x0 - 1e-9, direction=+1)


@pytest.mark.parametrize("K", [14.0, 22.0])
def test_above_Fs_x0_is_the_ambiguous_equilibrium(K: float) -> None:
    # Both directions possible (F+ = K > Fs, F- = -K < -Fs): the rule moves
    # towards the sign of F+ + F- = -2 k (x - x0), and stays when it is zero.
    params = preset()
    assert_stays(params, K, params.x0)
    for dx in (1e-9, 1e-6, 0.99 * (K - params["friction.Fs"]) / params["plant.k"]):
        # pushed away from x0 by the control, not back: the equilibrium is unstable
        assert_moves(params, K, params.x0 + dx, direction=-1)
        assert_moves(params, K, params.x0 - dx, direction=+1)
