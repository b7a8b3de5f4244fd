"""Return map, cycles, continuation, equilibrium sets and the describing function
on problems whose answers are known independently."""

from __future__ import annotations

import math

import numpy as np
import pytest

from emva import load_params, simulate
from emva.bifurcation import (
    ContinuationOptions,
    KeyOnFrictionNonlinearity,
    ReturnMap,
    check_equilibrium_set,
    continue_cycles,
    describing_function_estimate,
    equilibrium_set,
    find_cycle,
)
from emva.bifurcation._model import gain_law
from emva.bifurcation.describing import _balance_gain
from emva.bifurcation.separatrix import edge_orbit

FS, K_SPRING = 13.9, 1.0e5


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def rmap(params):
    return ReturnMap(params)


def test_equilibrium_set_closed_form_and_simulation(params):
    for K in (0.0, 4.4, 10.5, 13.8):
        eq = equilibrium_set(params, K)
        w = (FS - K) / K_SPRING
        assert eq.method.startswith("closed form")
        assert (eq.lo, eq.hi) == pytest.approx((params.x0 - w, params.x0 + w), abs=1e-15)
        assert check_equilibrium_set(params, eq).agrees
    past = equilibrium_set(params, 14.0)
    assert not past.stable and past.unstable == params.x0
    check = check_equilibrium_set(params, past)
    assert check.inside_rest and check.outside_slip  # the kernel's tie rule at x0


def test_equilibrium_set_with_saturated_bounds_matches_the_simulator(params):
    """At 6 A the coils cannot beat Fs at x0: the set never collapses and is found
    from the saturated rest forces, which the simulator confirms."""
    weak = params.replace({"magnet.Imax": 6.0, "control.catch_current": 6.0})
    for K in (8.0, 20.0):
        eq = equilibrium_set(weak, K)
        assert eq.stable and not eq.method.startswith("closed form")
        assert eq.hi - eq.lo > 2 * (FS - 7.1) / K_SPRING
        assert check_equilibrium_set(weak, eq).agrees


def test_return_map_domain(rmap, params):
    x0 = params.x0
    inside = rmap.evaluate(x0 + 0.5 * (FS - 10) / K_SPRING, 10.0)
    assert inside.half.kind == "stick" and not inside.defined
    beyond = rmap.evaluate(params["plant.x_max"] + 1e-6, 10.0)
    assert beyond.half.kind == "impact"
    ok = rmap.evaluate(5e-3, 10.0)
    assert ok.defined and ok.half.x < x0 < ok.x
    assert ok.period == pytest.approx(2 * math.pi * math.sqrt(0.15 / K_SPRING), rel=0.01)


def test_cycle_is_what_a_long_simulation_converges_to(rmap, params):
    cyc = find_cycle(rmap, 10.0, 5e-3)
    assert cyc.stable and 0 < cyc.multiplier < 1 and cyc.residual < 1e-12
    traj = simulate(params, gain_law(10.0), x_init=5e-3, t_end=0.6)
    turns = traj.events.of_kind("turn")
    right = turns.x[turns.x > params.x0]
    assert right[-1] == pytest.approx(cyc.x, abs=1e-9)
    # the multiplier predicts the decay of the distance to the cycle
    d = np.abs(right[5:15] - cyc.x)
    ratio = np.exp(np.mean(np.diff(np.log(d))))
    assert ratio == pytest.approx(cyc.multiplier, rel=0.02)


def test_continuation_passes_the_fold(rmap):
    start = find_cycle(rmap, 8.0, 4.3e-3)
    branch = continue_cycles(rmap, start, ContinuationOptions(k_range=(0.0, 12.0)))
    assert len(branch.folds) == 1
    assert branch.ends[0].reason == "equilibrium set"
    assert branch.ends[1].reason == "k range"
    i = branch.folds[0]
    k_fold = min(branch.K[i], branch.K[i + 1])
    assert 4.4 < k_fold < 4.8
    assert np.min(branch.K) > 4.6 and branch.K[-1] == pytest.approx(12.0, abs=0.5)
    st = branch.stable
    assert not st[: i + 1].any() and st[i + 1:].all()
    # each continued point is a fixed point
    for K, x in zip(branch.K[::7], branch.x[::7], strict=True):
        assert abs(rmap(x, K) - x) < 1e-11


def test_edge_orbit_reaches_the_edge_with_zero_velocity(params):
    eq = equilibrium_set(params, 4.8)
    x, v = edge_orbit(params, 4.8, side=-1)
    assert x[-1] == pytest.approx(eq.lo, abs=1e-12) and abs(v[-1]) < 1e-9
    assert (v[:-1] < 0).all()
    assert x[0] == pytest.approx(eq.hi, abs=2e-6)  # it comes from the other edge


def test_describing_function_by_python_control(params):
    nl = KeyOnFrictionNonlinearity.from_params(params, 8.0)
    import control as ct

    # the closed-form describing function agrees with python-control's numerical one
    # away from the Stribeck layer (many samples per period there)
    V = 0.5
    numeric = ct.describing_function(lambda v: nl(v), [V], num_points=20000,
                                     try_method=False)[0]
    assert complex(numeric).real == pytest.approx(nl.describing_function(V).real, rel=2e-3)
    est = describing_function_estimate(params, [5.0, 8.0, 13.0, 20.0])
    for c in est.cycles:
        assert _balance_gain(params, c.V) == pytest.approx(c.K, abs=1e-9)
        assert c.omega == pytest.approx(math.sqrt(K_SPRING / 0.15))
    by_k = {K: sorted(c.X for c in est.cycles if c.K == K) for K in (5.0, 8.0, 13.0)}
    assert all(len(v) == 2 for v in by_k.values())  # unstable inside, stable outside
    unstable = [by_k[K][0] for K in (5.0, 8.0, 13.0)]
    assert unstable[0] > unstable[1] > unstable[2] > 0  # shrinks towards the Hopf point
    assert est.hopf_K == FS and 4.4 < est.fold_K < 4.8


def test_result_objects_draw_themselves(rmap, params, tmp_path):
    from emva.bifurcation import OrbitOptions, analyse_orbits, phase_portraits, sweep
    from emva.bifurcation.sweep import SweepOptions

    branch = continue_cycles(rmap, find_cycle(rmap, 10.0, 4.7e-3),
                             ContinuationOptions(k_range=(9.0, 11.0)))
    orbits = analyse_orbits(params, OrbitOptions(separatrix_points=6, describing_points=3,
                                                 equilibrium_checks=1))
    portrait = phase_portraits(params, [4.8], t_end=0.02, samples=300, orbits=orbits)[0]
    swept = sweep(params, options=SweepOptions(kmin=14, kmax=15, dk=1, transient=0.02,
                                               samples=4))
    for name, obj in (("branch", branch), ("orbits", orbits), ("portrait", portrait),
                      ("sweep", swept)):
        path = tmp_path / f"{name}.png"
        obj.plot(path)
        assert path.stat().st_size > 10_000, name
    roles = [o.role for o in portrait.orbits]
    assert roles.count("separatrix") == 2 and "stable cycle" in roles


def test_describing_function_cycles_match_python_controls_nyquist_intersections(params):
    import control as ct

    from emva.bifurcation import plant_transfer_function

    K = 8.0
    est = describing_function_estimate(params, [K])
    nl = KeyOnFrictionNonlinearity.from_params(params, K)
    w0 = math.sqrt(K_SPRING / 0.15)
    V = np.geomspace(1e-4, 2.0, 400)
    resp = ct.describing_function_response(plant_transfer_function(params), nl, V,
                                           omega=w0 * np.linspace(0.9, 1.1, 41), refine=True,
                                           warn_nyquist=False)
    found = sorted(a for a, _w in resp.intersections)
    ours = sorted(c.V for c in est.cycles)
    # every Nyquist intersection is one of the closed form's cycles; python-control's
    # straight-segment locus misses the inner one, where -1/N passes through infinity
    assert len(ours) == 2 and found
    for a in found:
        assert min(abs(a - v) / v for v in ours) < 1e-3


def test_describing_function_without_damping_or_friction():
    from emva import load_params

    # b = 0 has no resonance peak (G(j w0) infinite): the estimate still answers
    est = describing_function_estimate(load_params().replace({"friction.b": 0.0}), [8.0])
    assert [c.stable for c in est.cycles] == [False]
    free = load_params().replace({"friction.Fc": 0.0, "friction.Fs": 0.0})
    est = describing_function_estimate(free, [5.0])
    # pure viscous damping: one stable cycle with velocity amplitude 4 K / (pi b)
    (cyc,) = est.cycles
    assert cyc.stable and cyc.V == pytest.approx(4 * 5.0 / (math.pi * 7.5), rel=1e-9)


@pytest.mark.parametrize("a", [1e2, 1e4, 1e7])
def test_stribeck_integral_for_large_amplitudes(a):
    from emva.bifurcation.describing import _stribeck_integral

    # far above the Stribeck velocity only t ~ 1/a matters: 2/a^2 (delta = 1), 1/a^2 (2)
    assert _stribeck_integral(a, 1.0) == pytest.approx(2 / a**2, rel=1e-3)
    assert _stribeck_integral(a, 2.0) == pytest.approx(1 / a**2, rel=1e-3)
