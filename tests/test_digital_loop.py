"""The sampled loop against the ideal one, the bench's K = 22 N run, seeds."""

from __future__ import annotations

import numpy as np
import pytest

from emva import KeyOnLaw, load_params
from emva.bench.compare import convergence_to_ideal, diagram_landmarks
from emva.bench.keyon import digital_keyon
from emva.bench.sweep import digital_sweep
from emva.digital import DigitalChain, DigitalLoop, simulate_digital


@pytest.fixture(scope="module")
def params():
    return load_params(preset="dibernardo2012")


def test_converges_to_the_ideal_loop_at_first_order(params):
    """Noise off, no sensor lag, plain difference, ideal actuation: as Ts
    halves, the turning points approach those of the ideal simulator with a
    measured order of one (zero-order hold and difference delay are O(Ts))."""
    study = convergence_to_ideal(params, K=22.0, periods=(70e-6, 35e-6, 17.5e-6, 8.75e-6))
    print("convergence", study.to_dict())
    assert np.all(np.diff(study.x_errors) < 0)
    assert 0.85 < study.rate < 1.15
    assert 0.85 < study.t_rate < 1.15
    assert study.x_errors[-1] < 1e-5  # m, at Ts = 8.75 us
    assert study.t_errors[-1] < 1e-4  # s


def test_defaults_enter_the_open_target_within_100_ms_at_K_22(params):
    """Whole chain with the defaults (noise, 37 kHz sensor, estimator, dead zone
    from the noise, hysteresis coils at 12 V) and the preset's kick-off."""
    r = digital_keyon(params, 22.0)
    print("digital K = 22:", {k: r.to_dict()[k] for k in ("t_k", "x_k", "v_k", "t_seat",
                                                         "v_seat", "i_lower_max")})
    assert r.reached and r.t_k <= 0.1
    assert r.spec_ok and not r.spec_failures
    assert r.caught
    assert r.t_detect >= r.t_k  # the controller sees the entry through its chain, later
    assert max(r.i_upper_max, r.i_lower_max) <= params["magnet.Imax"]
    assert r.eps > 0  # chosen from the estimator's noise
    assert 0 < r.estimator_delay.phase_deg < 90
    # the target ellipse holds the entry state
    level = ((r.x_k - params["target.x_open"]) / params["target.rx"]) ** 2 + (
        r.v_k / params["target.rv"]) ** 2
    assert level == pytest.approx(1.0, abs=1e-6)


def test_same_seed_same_run_other_seed_other_noise(params):
    a = digital_keyon(params, 22.0, samples=501)
    b = digital_keyon(params, 22.0, samples=501)
    assert a.to_dict() == b.to_dict()
    np.testing.assert_array_equal(a.trajectory.x, b.trajectory.x)
    np.testing.assert_array_equal(a.trajectory.controller.v_hat, b.trajectory.controller.v_hat)
    other = digital_keyon(params.replace({"sensor.seed": 7}), 22.0, samples=501)
    assert not np.array_equal(other.trajectory.controller.x_hat,
                              a.trajectory.controller.x_hat[:other.trajectory.controller
                                                            .x_hat.size])


def test_noise_free_chain_is_deterministic_in_the_seed(params):
    quiet = params.replace({"sensor.noise_std": 0.0, "sensor.quantum": 0.0})
    a = digital_keyon(quiet, 22.0, samples=101)
    b = digital_keyon(quiet.replace({"sensor.seed": 3}), 22.0, samples=101)
    assert a.t_k == b.t_k and a.x_k == b.x_k


def test_state_survives_between_runs(params):
    """Running to t1 then t2 equals running to t2 at once (noise off)."""
    quiet = params.replace({"sensor.noise_std": 0.0})
    law = KeyOnLaw.from_params(quiet)
    once = simulate_digital(quiet, law, t_end=0.02)
    loop = DigitalLoop(quiet, law)
    loop.run(0.0123)
    twice = loop.run(0.02)
    assert twice.final["x"] == pytest.approx(once.final["x"], abs=1e-12)
    assert twice.final["v"] == pytest.approx(once.final["v"], abs=1e-9)


def test_dead_zone_without_kickoff_never_starts(params):
    law = KeyOnLaw.from_params(params, kickoff=False)
    traj = simulate_digital(params, law, t_end=0.05)
    assert traj.status == "rest"
    assert traj.final["x"] == params.x0
    assert len(traj.events.of_kind("slip")) == 0


def test_sample_instants_are_the_control_period(params):
    traj = simulate_digital(params, t_end=0.007)
    ts = params["sensor.sample_period"]
    np.testing.assert_allclose(np.diff(traj.controller.t), ts, rtol=0, atol=1e-15)
    expected = int(np.sum(np.arange(200) * ts <= 0.007))
    assert traj.stats["samples"] == traj.controller.t.size == expected


def test_bench_diagram_has_the_ideal_regions_in_order(params):
    """Forward from the release state, backward from near the closed stop:
    rest, then cycles, then impacts, as in the ideal diagram (Fig. 15)."""
    Ks = [3.0, 10.0, 15.0, 18.0, 24.0, 28.0]
    fwd = digital_sweep(params, Ks, "forward", transient=0.15, samples=8)
    bwd = digital_sweep(params, Ks[::-1], "backward", transient=0.15, samples=8)
    kinds = {K: set(fwd.table.kind[fwd.table.K == K]) for K in Ks}
    assert kinds[3.0] == {"rest"} and kinds[10.0] == {"rest"}
    assert kinds[15.0] == {"turn"} and kinds[18.0] == {"turn"}
    assert "impact" in kinds[24.0] and "impact" in kinds[28.0]
    assert "impact" in set(bwd.table.kind[bwd.table.K == 28.0])
    marks = diagram_landmarks(type(fwd.table).concat([fwd.table, bwd.table]), params)
    assert 10.0 <= marks["hopf"]["K"] <= 15.0
    assert 18.0 <= marks["grazing"]["K"] <= 24.0
    assert marks["fold"] is None or marks["fold"]["K"] <= marks["hopf"]["K"]


def test_zero_order_hold_on_the_current_references(params):
    """With the ideal actuator the force between two samples is that of the
    held references at the true gaps: u(t) = F(il_k, xM - x(t)) - F(iu_k, x(t))."""
    chain = DigitalChain.ideal(70e-6, params)
    t_eval = np.linspace(0.00213, 0.00987, 57)  # between sample instants
    loop = DigitalLoop(params, KeyOnLaw.from_params(params), chain=chain)
    traj = loop.run(0.01, t_eval)
    rec = traj.controller
    k = np.searchsorted(rec.t, traj.t, side="right") - 1
    xM = params["plant.xM"]
    expected = (loop.force.force(rec.iref_lower[k], xM - traj.x)
                - loop.force.force(rec.iref_upper[k], traj.x))
    np.testing.assert_allclose(traj.u, expected, rtol=1e-12, atol=1e-12)
    assert np.all((traj.i_upper == 0) | (traj.i_lower == 0))
    assert np.any(traj.u != 0)
