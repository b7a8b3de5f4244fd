"""Key-on strategies: resonance excitation, the current-limit bound, the comparison."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import emva
from emva._strategy_laws import square_wave, square_wave_next_switch
from emva.errors import ParameterError
from emva.strategies import UNBOUNDED, BoundLaw, ResonanceLaw, natural_frequency
from emva.strategies.compare import (
    default_strategies,
    strategy_monte_carlo,
    time_energy_front,
)
from emva.strategies.energy import keyon_supply_energy
from emva.strategies.run import Strategy, run_strategy
from emva.target import TargetRegion


@pytest.fixture(scope="module")
def preset():
    return emva.load_params()


# -- the square wave ------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(t=st.floats(0, 0.5), freq=st.floats(1, 2000), duty=st.floats(0.05, 1.0),
       phase=st.floats(0, 0.999))
def test_square_wave_switches_where_it_says(t, freq, duty, phase):
    ts = square_wave_next_switch(t, freq, duty, phase)
    assert t < ts <= t + 0.5 / freq * (1 + 1e-9)
    before = square_wave(t, 3.0, freq, duty, phase)
    # the value holds on [t, ts) and changes there (a duty of 1 never pauses)
    assert square_wave(t + 0.999 * (ts - t), 3.0, freq, duty, phase) == before
    after = square_wave(ts, 3.0, freq, duty, phase)
    if duty < 1.0 - 1e-6:
        assert after != before
    else:
        assert after == -before


def test_square_wave_is_a_full_period_of_both_coils():
    f = 100.0
    t = np.linspace(0, 0.01, 1001, endpoint=False) + 1e-7
    u = np.array([square_wave(x, 2.0, f, 0.5, 0.0) for x in t])
    assert np.allclose(u[(t % 0.01) < 0.0025], 2.0)
    assert np.allclose(u[((t % 0.01) > 0.0025) & ((t % 0.01) < 0.005)], 0.0)
    assert np.allclose(u[((t % 0.01) > 0.005) & ((t % 0.01) < 0.0075)], -2.0)


def test_resonance_law_checks_its_settings(preset):
    with pytest.raises(ParameterError, match="resonance_duty"):
        ResonanceLaw(K=10.0, frequency=100.0, duty=0.0)
    with pytest.raises(ParameterError, match="frequency"):
        ResonanceLaw(K=10.0, frequency=0.0)
    with pytest.raises(ParameterError, match="resonance_ratio"):
        ResonanceLaw.from_params(preset, ratio=-1.0)
    law = ResonanceLaw.from_params(preset)
    assert law.frequency == pytest.approx(math.sqrt(1e5 / 0.15) / (2 * math.pi))


# -- resonance at the natural frequency: the forced oscillator's closed form -------------


@pytest.mark.parametrize("changes", [{}, {"plant.k": 1.6e5, "plant.m": 0.11}])
def test_resonance_grows_as_the_forced_oscillator(preset, changes):
    """Frictionless, undamped, square force F at f_n in phase with the release:
    each half period is half a turn about the shifted centre ``+-F/k``, so the
    n-th turning point lies at ``(-1)^(n+1) 2 n F / k`` at ``t = n / (2 f_n)``
    (the harmonic envelope 2 F t / (pi m w) at those instants)."""
    p = preset.replace({**changes, "friction.Fc": 0.0, "friction.Fs": 0.0, "friction.b": 0.0})
    F, n = 2.0, 30
    f = natural_frequency(p)
    traj = emva.simulate(p, ResonanceLaw(K=F, frequency=f), t_end=(n + 0.25) / (2 * f))
    turns = traj.events.of_kind("turn", "stick")
    assert len(turns) == n
    j = np.arange(1, n + 1)
    expected = (-1.0) ** (j + 1) * 2 * j * F / p["plant.k"]
    np.testing.assert_allclose(turns.x - p.x0, expected, rtol=1e-4)
    np.testing.assert_allclose(turns.t * 2 * f, j, atol=1e-6)
    envelope = 2 * F * turns.t / (math.pi * p["plant.m"] * 2 * math.pi * f)
    np.testing.assert_allclose(np.abs(turns.x - p.x0), envelope, rtol=1e-4)


def test_detuned_resonance_beats_instead_of_growing(preset):
    """Off resonance the undamped amplitude stays bounded (it beats)."""
    p = preset.replace({"friction.Fc": 0.0, "friction.Fs": 0.0, "friction.b": 0.0})
    F, f = 2.0, natural_frequency(p)
    traj = emva.simulate(p, ResonanceLaw(K=F, frequency=1.1 * f), t_end=0.2)
    amp = np.abs(traj.events.of_kind("turn").x - p.x0)
    # forced response of the fundamental 4F/pi at ratio 1.1: below 2 (4F/pi)/(k |1 - 1.21|)
    # plus the higher harmonics' share; far below the 2 n F / k of resonance
    assert amp.max() < 2.5 * (4 * F / math.pi) / (p["plant.k"] * 0.21)
    assert amp.max() < 0.2 * 2 * len(amp) * F / p["plant.k"]


def test_bench_requests_the_square_wave_at_its_samples(preset):
    from emva.digital import simulate_digital

    law = ResonanceLaw.from_params(preset, force=15.0)
    traj = simulate_digital(preset, law, t_end=0.02)
    rec = traj.controller
    want = [square_wave(t, 15.0, law.frequency, 1.0, 0.0) for t in rec.t]
    np.testing.assert_array_equal(rec.u_request, want)


# -- the current-limit bound ---------------------------------------------------------


def test_pumping_at_the_bound_for_ever_never_enters(preset):
    """u at the bound in the direction of v, never stopping: region IV, both stops hit."""
    from emva.control import KeyOnLaw

    law = KeyOnLaw.from_params(preset, K=UNBOUNDED)
    r = run_strategy(preset, Strategy("paper", "unbounded", law), samples=2,
                     measure_energy=False)
    assert not r.reached
    assert r.strokes > 20


VALVES = {
    "preset": {},
    "12 A": {"magnet.Imax": 12.0},
    "14 A": {"magnet.Imax": 14.0},
    "20 A": {"magnet.Imax": 20.0},
    "stiff": {"plant.k": 1.3e5, "magnet.Imax": 22.0},
    "light, high Coulomb": {"plant.m": 0.1, "friction.Fc": 6.0, "friction.Fs": 10.0},
    "slippery": {"friction.Fc": 2.0, "friction.Fs": 6.0, "friction.b": 3.0},
}


@pytest.mark.parametrize("name", list(VALVES))
def test_bound_is_faster_than_every_strategy_at_the_same_imax(preset, name):
    p = preset.replace(VALVES[name]) if VALVES[name] else preset
    bound = run_strategy(p, Strategy("bound", "", BoundLaw.from_params(p)), samples=2,
                         measure_energy=False)
    assert bound.reached
    others = [run_strategy(p, s, samples=2, measure_energy=False)
              for s in default_strategies(p) if s.name != "bound"]
    others += [q.ideal for q in time_energy_front(p, bench=False) if q.strategy != "bound"]
    entered = [r.t_k for r in others if r.reached]
    assert entered, "no other strategy entered: the comparison says nothing"
    assert bound.t_k < min(entered)


def test_bound_reaches_its_energy_target_inside_omega(preset):
    law = BoundLaw.from_params(preset)
    region = TargetRegion.from_params(preset)
    x_rest = region.x_threshold + 0.25 * region.rx
    assert law.energy_target == pytest.approx(0.5 * 1e5 * (x_rest - preset.x0) ** 2)
    r = run_strategy(preset, Strategy("bound", "", law))
    assert r.reached and r.spec_ok
    assert r.peak_current == pytest.approx(preset["magnet.Imax"], rel=1e-9)


# -- metrics -------------------------------------------------------------------------


def test_supply_energy_of_constant_currents_is_r_i2_t(preset):
    t = np.linspace(0, 0.02, 101)
    traj = SimpleNamespace(t=t, i_upper=np.full(t.size, 3.0), i_lower=np.full(t.size, 4.0))
    e = keyon_supply_energy(preset, traj, 0.01)
    assert e == pytest.approx(preset["coil.R"] * 25.0 * 0.01)


def test_bench_energy_is_the_supply_energy_above_its_copper_loss(preset):
    """On the bench the supply also pays the stored magnetic energy and the
    magnets' mechanical work (friction, the valve's energy at the entry): more
    than the copper loss of the same run's currents, but of its order."""
    s = default_strategies(preset)[0]
    run = run_strategy(preset, s, bench=True)
    region = emva.TargetRegion.from_params(preset)
    traj = emva.simulate_digital(preset, s.law, t_end=1.05 * preset["target.t_max"],
                                 t_eval=8001, target=region, stop_at_target=True)
    assert traj.entry.t == run.t_k  # the same run
    copper = keyon_supply_energy(preset, SimpleNamespace(
        t=traj.t, i_upper=traj.i_upper, i_lower=traj.i_lower), run.t_k)
    assert copper < run.energy < 2.0 * copper


def test_ideal_energy_matches_the_inverted_currents(preset):
    """The paper's law at K: during the key-on the force is K (kick-off aside), so
    the copper loss is R i(K, x)^2 integrated; the sampled estimate converges."""
    s = default_strategies(preset)[0]
    coarse = run_strategy(preset, s, samples=4001).energy
    fine = run_strategy(preset, s, samples=32001).energy
    assert coarse == pytest.approx(fine, rel=2e-3)


def test_run_metrics_of_the_paper_law_match_keyon(preset):
    r = run_strategy(preset, default_strategies(preset)[0])
    ref = emva.keyon(preset, 22.0, catch=False)
    assert r.t_k == pytest.approx(ref.t_k, abs=1e-12)
    assert r.spec_ok == ref.spec_ok
    assert r.i_lower_max == pytest.approx(ref.i_lower_max, rel=1e-3)
    assert r.strokes >= 2


# -- Monte Carlo: same seed, same numbers, wherever it runs ----------------------------


def test_monte_carlo_same_numbers_locally_and_on_dask(preset):
    from distributed import LocalCluster

    from emva.runner import make_runner

    strategies = default_strategies(preset)
    serial = strategy_monte_carlo(preset, strategies, samples=12, seed=3, chunk=5)
    with make_runner(2) as runner:
        local = strategy_monte_carlo(preset, strategies, samples=12, seed=3, runner=runner,
                                     chunk=5)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster, \
            make_runner(scheduler=cluster.scheduler_address) as runner:
        remote = strategy_monte_carlo(preset, strategies, samples=12, seed=3, runner=runner,
                                      chunk=5)
    for other in (local, remote):
        np.testing.assert_array_equal(serial.ok, other.ok)
        np.testing.assert_array_equal(serial.t_k, other.t_k)
        np.testing.assert_array_equal(serial.strokes, other.strokes)
    other_seed = strategy_monte_carlo(preset, strategies, samples=12, seed=4)
    assert not np.array_equal(np.nan_to_num(serial.t_k), np.nan_to_num(other_seed.t_k))


def test_monte_carlo_shares_the_draws_between_strategies(preset):
    """One strategy's numbers do not depend on which others run beside it."""
    s = default_strategies(preset)
    both = strategy_monte_carlo(preset, s, samples=8, seed=1)
    alone = strategy_monte_carlo(preset, s[2:3], samples=8, seed=1)
    np.testing.assert_array_equal(both.t_k[2], alone.t_k[0])


def test_quantiles_count_a_missing_entry_as_infinite(preset):
    s = default_strategies(preset)
    mc = strategy_monte_carlo(preset, s, samples=10, seed=0)
    mc = type(mc)(mc.strategies, mc.ok, mc.reached.copy(), mc.t_k, mc.strokes, 0, 0)
    mc.reached[0, :] = False
    assert math.isinf(mc.t_k_quantile(0.5)[0])
    assert np.isfinite(mc.t_k_quantile(0.5)[3])


# -- command line ----------------------------------------------------------------------


def test_cli_strategies_json_table_and_figure(capsys, tmp_path):
    import json

    from emva.cli import main

    fig = tmp_path / "strategies.png"
    argv = ["strategies", "--mc", "6", "--detuning-mc", "4", "--workers", "1", "--json",
            "--plot", str(fig)]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["strategy"] for r in data["rows"]] == ["paper", "energy", "resonance", "bound"]
    assert data["samples"] == 6 and data["bound_is_fastest"] is True
    assert {"frequency_claim_holds", "friction_claim_holds"} <= set(data["verdict"])
    assert len(data["detuning"]["rows"]) == 21
    assert fig.stat().st_size > 10_000
    assert main(["strategies", "--mc", "4", "--detuning-mc", "0", "--workers", "1"]) == 0
    text = capsys.readouterr().out
    assert "resonance" in text and "paper's claim" in text


@pytest.mark.parametrize("argv, needle", [
    (["strategies", "--mc", "0"], "--mc"),
    (["strategies", "--set", "strategies.resonance_duty=1.5"], "strategies.resonance_duty"),
    (["strategies", "--plot", "x.txt"], "--plot"),
])
def test_cli_strategies_bad_input_is_one_line(capsys, argv, needle):
    from emva.cli import main

    with pytest.raises(SystemExit) as exc:
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


def test_force_table_valve_takes_overrides_and_the_comparison():
    """A tabulated force map leaves magnet.a at its placeholder 0; changing any other
    value (every Monte Carlo draw does) must not trip over it."""
    p = emva.load_params(preset="dibernardo2012_table")
    q = p.replace({"plant.k": 1.02e5})
    assert q["plant.k"] == 1.02e5 and q["magnet.law"] == "table"
    mc = strategy_monte_carlo(p, default_strategies(p), samples=3, seed=0)
    assert mc.reached[3].all()  # the bound enters on every draw


def test_bench_gain_change_moves_the_resonance_amplitude(preset):
    from emva.digital import DigitalLoop

    loop = DigitalLoop(preset, ResonanceLaw.from_params(preset, force=15.0))
    loop.set_gain(9.0)
    traj = loop.run(0.01)
    assert np.abs(traj.controller.u_request).max() == 9.0


def test_monte_carlo_on_the_bench_uses_the_bench(preset):
    s = default_strategies(preset)
    ideal = strategy_monte_carlo(preset, s, samples=2, seed=0)
    bench = strategy_monte_carlo(preset, s, samples=2, seed=0, bench=True)
    assert bench.simulator == "bench" and ideal.simulator == "ideal"
    # the bench's chain delays the paper's law (about 69 ms against 50 ms nominal),
    # here one draw past the simulated time: no entry
    late = np.where(bench.reached[0], bench.t_k[0], np.inf)
    assert np.all(late > ideal.t_k[0] + 0.01)
    assert bench.reached[3].all()
