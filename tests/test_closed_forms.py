"""The simulator against closed-form solutions.

(a) Coulomb oscillator, (b) frictionless free oscillation, (c) viscous
damping, (d) bouncing on a stop with restitution. All open loop (no control
input) except (d), whose force into the stop is a long kick-off pulse.

Each runs through both simulators (``SIMULATORS``): the ideal loop and the
virtual bench with the ideal chain. Open loop, or with a constant pulse that
the ideal actuator applies at its bound, sampling changes nothing, so both
meet the same closed forms to the same tolerances.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _support import (
    ACCURATE,
    KICK_T,
    SIMULATORS,
    TIGHT,
    bounce_law,
    energy,
    frictionless,
    omega,
    run,
    variant,
)

import emva

pytestmark = pytest.mark.parametrize("sim", SIMULATORS)

# -- (a) Coulomb oscillator: Fs = Fc, b = 0, K = 0 ---------------------------------


def coulomb_turning_points(d0: float, fc: float, fs: float, k: float) -> np.ndarray:
    """Spring deflections at the successive turning points, released at rest at d0.

    Each half swing is harmonic about the shifted centre -s Fc / k, so the
    amplitude drops by 2 Fc / k; the armature sticks at the first turning
    point where |k d| <= Fs (and not before: it starts outside that band).
    """
    d = [d0]
    while abs(k * d[-1]) > fs:
        d.append(-math.copysign(1.0, d[-1]) * (abs(d[-1]) - 2.0 * fc / k))
    return np.array(d[1:])


@pytest.mark.parametrize(("fc", "d0"), [(4.0, 3.0e-3 + 1.3e-5), (2.5, -2.7e-3 - 7.1e-6),
                                        (13.9, 3.1e-3)])
def test_coulomb_oscillator_loses_2fc_over_k_each_half_swing(sim: str, fc: float,
                                                             d0: float) -> None:
    params = variant(friction__Fc=fc, friction__Fs=fc, friction__b=0.0)
    k, x0 = params["plant.k"], params.x0
    half_period = math.pi / omega(params)
    expected = coulomb_turning_points(d0, fc, fc, k)
    assert expected.size >= 5  # a real test: several half swings

    traj = run(sim, params, emva.OPEN_LOOP, x_init=x0 + d0, t_end=(expected.size + 3)
                         * half_period)  # default SimulationOptions suffice

    assert traj.status == "rest"
    turns = traj.events.of_kind("turn", "stick")
    assert turns.kind == ["turn"] * (expected.size - 1) + ["stick"]
    np.testing.assert_allclose(turns.x - x0, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(turns.t, half_period * np.arange(1, expected.size + 1),
                               rtol=0, atol=1e-9)
    assert abs(k * (turns.x[-1] - x0)) <= fc  # stuck inside the static band
    assert abs(k * (turns.x[-2] - x0)) > fc  # and not one turn earlier
    assert traj.final["x"] == turns.x[-1] and traj.final["v"] == 0.0
    assert len(traj.events.of_kind("impact")) == 0


# -- (b) frictionless free oscillation: energy over 1,000 periods ------------------


@pytest.mark.parametrize("d0", [2.0e-3, -3.0e-3])
def test_free_oscillation_keeps_energy_over_1000_periods(sim: str, d0: float) -> None:
    # Stops at x0 -/+ 3.22 mm: amplitudes of 2 and 3 mm never touch them.
    # Integrator: TIGHT = SimulationOptions(rtol=1e-13, atol_x=1e-16,
    # atol_v=1e-13); the defaults (rtol = 1e-8) lose 3.7e-5 relative over 1,000
    # periods: DP5 is not symplectic, its energy error grows with rtol and time.
    params = frictionless()
    x0 = params.x0
    period = 2.0 * math.pi / omega(params)
    t_end = 1000.25 * period  # end between two turning points, not on one
    traj = run(sim, params, emva.OPEN_LOOP, x_init=x0 + d0, t_end=t_end,
                         t_eval=4001, options=TIGHT)
    assert traj.status == "completed"
    e0 = energy(params, x0 + d0, 0.0)

    turns = traj.events.of_kind("turn")
    assert len(turns) == 2000
    assert len(traj.events.of_kind("impact", "stick")) == 0
    np.testing.assert_allclose(energy(params, turns.x, turns.v), e0, rtol=1e-9, atol=0)
    np.testing.assert_allclose(energy(params, traj.x, traj.v), e0, rtol=1e-9, atol=0)
    final = traj.final
    assert energy(params, final["x"], final["v"]) == pytest.approx(e0, rel=1e-9, abs=0)
    # the period is the harmonic one (turning points every half period)
    np.testing.assert_allclose(turns.t, 0.5 * period * np.arange(1, 2001), rtol=0, atol=1e-9)


# -- (c) viscous friction only: the damped oscillator ---------------------------------


def damped(params: emva.Params, d0: float, v0: float, t: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """Deflection and velocity of the underdamped oscillator m d'' + b d' + k d = 0."""
    zeta, w, wd = damping(params)
    a, c = d0, (v0 + zeta * w * d0) / wd
    decay = np.exp(-zeta * w * t)
    d = decay * (a * np.cos(wd * t) + c * np.sin(wd * t))
    v = decay * ((wd * c - zeta * w * a) * np.cos(wd * t) - (wd * a + zeta * w * c)
                 * np.sin(wd * t))
    return d, v


def damping(params: emva.Params) -> tuple[float, float, float]:
    """Damping ratio, natural and damped angular frequencies."""
    m, k, b = params["plant.m"], params["plant.k"], params["friction.b"]
    zeta = b / (2.0 * math.sqrt(k * m))
    assert zeta < 1.0
    w = math.sqrt(k / m)
    return zeta, w, w * math.sqrt(1.0 - zeta * zeta)


def damped_turn_times(params: emva.Params, d0: float, v0: float, t_end: float) -> np.ndarray:
    """Zeros of the damped velocity in (0, t_end]: v ~ P cos(wd t) - Q sin(wd t)."""
    zeta, w, wd = damping(params)
    a, c = d0, (v0 + zeta * w * d0) / wd
    p, q = wd * c - zeta * w * a, wd * a + zeta * w * c
    first = math.atan2(p, q) % math.pi  # tan(wd t) = p / q
    times = (first + math.pi * np.arange(int(t_end * wd / math.pi) + 2)) / wd
    return times[(times > 0) & (times <= t_end)]


@pytest.mark.parametrize(("b", "d0", "v0", "t_end"),
                         [(7.5, 2.5e-3, -0.3, 0.2), (60.0, -2.0e-3, 1.0, 0.05)])
def test_viscous_damping_matches_the_damped_oscillator(sim: str, b: float, d0: float,
                                                       v0: float, t_end: float) -> None:
    params = frictionless(friction__b=b)
    x0 = params.x0
    traj = run(sim, params, emva.OPEN_LOOP, x_init=x0 + d0, v_init=v0, t_end=t_end,
                         t_eval=4001)  # default SimulationOptions
    assert traj.status == "completed"
    assert len(traj.events.of_kind("impact", "stick")) == 0
    d, v = damped(params, d0, v0, traj.t)
    np.testing.assert_allclose(traj.x - x0, d, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.v, v, rtol=0, atol=1e-6)

    turns = traj.events.of_kind("turn")
    exact_t = damped_turn_times(params, d0, v0, t_end)
    assert len(turns) == exact_t.size > 10
    np.testing.assert_allclose(turns.t, exact_t, rtol=0, atol=1e-9)
    d_turn, _ = damped(params, d0, v0, exact_t)
    np.testing.assert_allclose(turns.x - x0, d_turn, rtol=0, atol=1e-9)
    # the amplitude decays by exp(-zeta w pi / wd) per half swing
    zeta, w, wd = damping(params)
    amp = np.abs(turns.x - x0)
    np.testing.assert_allclose(amp[1:] / amp[:-1], math.exp(-zeta * w * math.pi / wd),
                               rtol=1e-5)


# -- (d) bouncing on a stop with restitution ------------------------------------------

def first_impact_speed(params: emva.Params) -> float:
    """Speed at the open stop from rest at x0 under spring + full lower coil force."""
    k, m, x0 = params["plant.k"], params["plant.m"], params.x0
    xm, x_max = params["plant.xM"], params["plant.x_max"]
    c = params["magnet.a"] * params["magnet.Imax"] ** 2
    g0 = params["magnet.g0"]
    work = c * (1.0 / (xm - x_max + g0) - 1.0 / (xm - x0 + g0)) - 0.5 * k * (x_max - x0) ** 2
    return math.sqrt(2.0 * work / m)


@pytest.mark.parametrize(("r", "accurate"), [(0.5, True), (0.8, True), (0.8, False)])
def test_bounce_on_a_stop_is_geometric_then_rests_then_leaves(sim: str, r: float,
                                                              accurate: bool) -> None:
    # Frictionless and the force only depends on x, so every flight off the stop
    # returns at the speed it left: incoming speeds are exactly v1 r^n. With
    # ACCURATE = SimulationOptions(rtol=1e-11, atol_x=1e-14, atol_v=1e-11) they
    # hold to 2e-9 m/s; the defaults (rtol = 1e-8) give them to ~5e-8 m/s.
    params = frictionless(impact__r=r)
    options = ACCURATE if accurate else emva.SimulationOptions()
    zeno_v = options.zeno_v
    traj = run(sim, params, bounce_law(), t_end=KICK_T + 5e-4, options=options)
    ev = traj.events
    impacts = ev.of_kind("impact")
    v1 = first_impact_speed(params)
    n_expected = math.ceil(math.log(zeno_v / v1) / math.log(r))  # r v_n < zeno_v first
    assert len(impacts) == n_expected
    assert np.all(impacts.x == params["plant.x_max"])
    assert impacts.v[0] == pytest.approx(v1, rel=1e-8)
    geometric = v1 * r ** np.arange(len(impacts))
    np.testing.assert_allclose(impacts.v, geometric, rtol=0, atol=2e-9 if accurate else 2e-7)

    kinds = ev.kind
    i_rest = kinds.index("rest_on_stop")
    assert kinds[i_rest - 1] == "impact" and i_rest == len(kinds) - 3
    rest = ev.records()[i_rest]
    assert rest["x"] == params["plant.x_max"] and rest["v"] == 0.0
    # the accumulation point: remaining flights 2 r v / a summed (a = net force / m)
    net = (-params["plant.k"] * (params["plant.x_max"] - params.x0)
           + params["magnet.a"] * params["magnet.Imax"] ** 2
           / (params["plant.xM"] - params["plant.x_max"] + params["magnet.g0"]) ** 2)
    t_rest = impacts.t[-1] + 2.0 * r * impacts.v[-1] / (net / params["plant.m"] * (1 - r))
    assert rest["t"] == pytest.approx(t_rest, abs=1e-10)
    # every flight between impacts turns once, near the stop
    assert kinds[1:i_rest].count("turn") == len(impacts) - 1
    # the pulse ends: the spring pulls the armature off the stop
    assert kinds[-2:] == ["kickoff_end", "leave_stop"]
    assert ev.t[-1] == pytest.approx(KICK_T, abs=1e-12)
    assert traj.status == "completed" and traj.final["v"] < 0.0


def test_bounce_without_restitution_rests_at_the_first_impact(sim: str) -> None:
    params = frictionless(impact__r=0.0)
    traj = run(sim, params, bounce_law(), t_end=KICK_T / 2)
    kinds = traj.events.kind
    assert kinds == ["start", "impact", "rest_on_stop"]
    assert traj.status == "held"
    final = {key: traj.final[key] for key in ("t", "x", "v")}
    assert final == {"t": KICK_T / 2, "x": params["plant.x_max"], "v": 0.0}


def test_elastic_bounce_returns_to_the_release_point(sim: str) -> None:
    params = frictionless(impact__r=1.0)
    traj = run(sim, params, bounce_law(), t_end=KICK_T - 1e-3, options=ACCURATE)
    impacts = traj.events.of_kind("impact")
    turns = traj.events.of_kind("turn")
    assert len(impacts) >= 3 and len(traj.events.of_kind("rest_on_stop")) == 0
    np.testing.assert_allclose(impacts.v, first_impact_speed(params), rtol=1e-8)
    # conservative: each return turns at the release point x0
    np.testing.assert_allclose(turns.x, params.x0, rtol=0, atol=1e-10)
