"""Pieces of the digital chain: sensor, estimator, coils, force table, parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from emva import Catch, KeyOnLaw, ParameterError, TargetRegion, load_params
from emva.digital import (
    CoilModel,
    DigitalChain,
    DigitalLoop,
    DigitalOptions,
    ForceTable,
    SensorModel,
    VelocityEstimator,
    simulate_digital,
)
from emva.digital import _kernel as DK
from emva.magnet import InverseSquareLaw


@pytest.fixture(scope="module")
def params():
    return load_params(preset="dibernardo2012")


def test_sensor_lag_is_exact_along_a_polynomial():
    """rule 3: z' = wc (x - z) along x(t) = x0 + h sum q_j (t/h)^(j+1)."""
    h, x0, z0, wc = 5e-5, 3.5e-3, 3.4e-3, 2 * math.pi * 37e3
    q = np.zeros((4, 4))
    q[0, :] = [0.8, -0.3, 0.05, -0.02]  # m/s, x's row: a few micrometres over the step
    span = 0.7 * h

    def x_of(t):
        th = t / h
        return x0 + h * sum(q[0, j] * th ** (j + 1) for j in range(4))

    sol = solve_ivp(lambda t, z: wc * (x_of(t) - z), (0, span), [z0], rtol=1e-13,
                    atol=1e-18, method="DOP853")
    assert DK.sensor_lag(z0, x0, h, q, span, wc) == pytest.approx(sol.y[0, -1], abs=1e-13)
    assert DK.sensor_lag(z0, x0, h, q, span, 0.0) == pytest.approx(x_of(span), abs=1e-18)


def test_backward_difference_delay_is_half_a_sample():
    est = VelocityEstimator(70e-6, order=0)
    d = est.delay_at(130.0)
    assert d.delay == pytest.approx(35e-6, rel=1e-3)
    assert d.gain == pytest.approx(1.0, rel=1e-3)


def test_estimator_delay_and_noise_grow_with_order_and_cutoff():
    lag = [VelocityEstimator(70e-6, n, 1000.0).delay_at(130.0).phase_deg for n in (1, 2, 4)]
    assert lag[0] < lag[1] < lag[2]
    low, high = VelocityEstimator(70e-6, 2, 500.0), VelocityEstimator(70e-6, 2, 2000.0)
    assert low.noise_gain() < high.noise_gain()
    assert low.delay_at(130.0).delay > high.delay_at(130.0).delay


def test_estimator_noise_matches_a_noise_run(params):
    """The dead zone is eps_sigmas x the velocity noise; measure that noise at rest."""
    chain = DigitalChain.from_params(params.replace({"sensor.quantum": 0.0}))
    traj = simulate_digital(params.replace({"sensor.quantum": 0.0}), KeyOnLaw.from_params(
        params, kickoff=False), chain=chain, t_end=0.3)
    measured = float(np.std(traj.controller.v_hat[200:]))
    assert measured == pytest.approx(chain.velocity_noise(), rel=0.1)
    assert traj.eps == pytest.approx(params["sensor.eps_sigmas"] * chain.velocity_noise())


def test_given_eps_wins(params):
    assert DigitalChain.from_params(params, eps=0.05).dead_zone() == 0.05
    assert DigitalChain.from_params(params.replace({"control.eps": 0.02})).dead_zone() == 0.02


def test_sensor_reading_is_quantised_and_clipped(params):
    P = np.zeros(20)
    S = np.zeros(DK.S_SIZE)
    S[DK.S_Q], S[DK.S_RANGE], S[DK.S_OFFSET] = 1e-5, 10e-3, 1e-3
    assert DK.measure(P, S, 2.3456e-3, 0.0) == pytest.approx(2.35e-3, abs=1e-12)
    assert DK.measure(P, S, 9.5e-3, 0.0) == pytest.approx(9e-3)  # clipped at the range
    assert DK.measure(P, S, -2e-3, 0.0) == pytest.approx(-1e-3)  # clipped at 0


def test_hysteresis_band_holds_a_constant_reference(params):
    """Armature held on the stop, constant reference: after the first rise the
    current never leaves [iref - band, iref + band]."""
    quiet = params.replace({"sensor.noise_std": 0.0, "sensor.quantum": 0.0})
    law = KeyOnLaw(K=0.0, law="none", kickoff=None)
    loop = DigitalLoop(quiet, law, x_init=quiet["plant.x_max"],
                       target=TargetRegion.from_params(quiet, "open"),
                       catch=Catch(15.0, "open"), options=DigitalOptions(stop_when_held=False))
    # the first sample sees the target and catches; the coil already carries 15 A
    loop.X[DK.X_IL] = 15.0
    traj = loop.run(0.03, np.linspace(0.0, 0.03, 30001))
    band = quiet["coil.band"]
    after = traj.i_lower
    assert after.min() >= 15.0 - band - 1e-6 and after.max() <= 15.0 + band + 1e-6
    assert after.min() < 15.0 - 0.9 * band and after.max() > 15.0 + 0.9 * band
    assert traj.stats["coil_switches"] > 20
    assert traj.final["x"] == quiet["plant.x_max"]


def test_hysteresis_band_during_the_keyon(params):
    """Moving armature: a current inside its band [iref - band, iref + outer_band]
    at a sample stays inside it up to the next sample, wherever the supply
    dominates the coil's back-EMF (at high speed it cannot, as on a bench)."""
    traj = simulate_digital(params, t_end=0.06, t_eval=np.linspace(0, 0.06, 60001))
    rec, t, n = traj.controller, traj.t, traj.t.size
    coil = CoilModel.from_params(params)
    k = np.searchsorted(rec.t, t, side="right") - 1  # reference in force at each output
    first = np.minimum(np.searchsorted(t, rec.t), n - 1)  # first output of each interval
    lo, hi = params["coil.band"], params["coil.outer_band"]
    checked = 0
    for iref, cur, gap in ((rec.iref_lower, traj.i_lower, params["plant.xM"] - traj.x),
                           (rec.iref_upper, traj.i_upper, traj.x)):
        emf = cur * coil.L_c * np.abs(traj.v) / (gap + coil.L_g0) ** 2
        authority = coil.V - coil.R * cur - emf
        worst = np.minimum.reduceat(authority, first)  # per sample interval
        e0 = cur[first] - iref
        start_ok = (e0 > -lo + 0.02) & (e0 < hi - 0.02) & (iref > 0) & (worst > 0)
        use = start_ok[k]
        e = cur[use] - iref[k][use]
        checked += int(use.sum())
        assert np.all(e >= -lo - 1e-6) and np.all(e <= hi + 1e-6)
    assert checked > 20000
    assert traj.stats["coil_switches"] > 100


def test_force_lags_the_request(params):
    """The coil cannot follow a step: the current rises at most at V / L."""
    coil = CoilModel.from_params(params)
    g = params.x0
    t_rise = coil.rise_time(8.0, g)
    assert t_rise > float(coil.inductance(g)) * 8.0 / coil.V  # slower than the V/L bound
    traj = simulate_digital(params, t_end=0.0005, t_eval=np.linspace(0, 0.0005, 11))
    assert traj.i_lower[-1] < 1.01 * coil.V / float(coil.inductance(g)) * 0.0005


def test_force_table_of_a_map_matches_the_law(tmp_path, params):
    law = InverseSquareLaw(params["magnet.a"], params["magnet.g0"])
    i = np.linspace(0.0, 20.0, 21)
    g = np.linspace(0.2e-3, 7.2e-3, 36)
    F = law.force(i[:, None], g[None, :])
    table = ForceTable.from_map(i, g, F)
    ii, gg = np.meshgrid(np.linspace(0.5, 19.5, 9), np.linspace(0.3e-3, 7e-3, 11))
    np.testing.assert_allclose(table.force(ii, gg), law.force(ii, gg), rtol=2e-3)
    f = law.force(ii, gg)
    np.testing.assert_allclose(table.force(table.current(f, gg), gg), f, rtol=1e-9)
    closed = ForceTable.from_law(law)
    np.testing.assert_allclose(closed.current(f, gg), ii, rtol=1e-12)


def test_tabulated_force_map_runs_the_digital_loop(tmp_path, params):
    law = InverseSquareLaw(params["magnet.a"], params["magnet.g0"])
    i = np.linspace(0.0, 20.0, 41)
    g = np.linspace(0.25e-3, 7.0e-3, 55)
    path = tmp_path / "map.csv"
    rows = ["i,g,F"] + [f"{float(a)!r},{float(b)!r},{float(law.force(a, b))!r}"
                        for a in i for b in g]
    path.write_text("\n".join(rows) + "\n")
    tab = params.replace({"magnet.law": "table", "magnet.table": str(path)})
    quiet = {"sensor.noise_std": 0.0, "sensor.quantum": 0.0}
    a = simulate_digital(params.replace(quiet), t_end=0.03)
    b = simulate_digital(tab.replace(quiet), t_end=0.03)
    ta, tb = a.events.of_kind("turn").t, b.events.of_kind("turn").t
    assert ta.size == tb.size > 3
    np.testing.assert_allclose(tb, ta, atol=2e-5)


@pytest.mark.parametrize("key,value", [
    ("coil.outer_band", 0.1), ("coil.R", 0.0), ("coil.outer_band", 20.0),
    ("sensor.filter_cutoff", 9000.0), ("sensor.sample_period", -1.0), ("sensor.seed", -1),
    ("sensor.filter_order", 9), ("sensor.noise_std", math.inf),
])
def test_bad_chain_parameters_are_refused(params, key, value):
    with pytest.raises(ParameterError, match=key.split(".")[1]):
        params.replace({key: value})


def test_sections_are_optional_with_documented_defaults(params):
    assert params["sensor.sample_period"] == 70e-6
    assert params["sensor.bandwidth"] == 37e3
    assert params["coil.V"] == 12.0
    s = SensorModel.from_params(params.replace({"sensor.bandwidth": 0.0}))
    assert math.isinf(s.bandwidth) and s.omega == 0.0
