"""Energy accounting: the supply energy of the bench against closed forms and itself."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _support import variant

from emva.control import KeyOnLaw, Kickoff
from emva.digital import DigitalChain
from emva.digital.actuator import CoilModel
from emva.digital.loop import DigitalLoop, DigitalOptions
from emva.energy import fixed_gap_coil_energy, phase_energy


@pytest.mark.parametrize("V, R", [(12.0, 0.5), (14.0, 0.8)])
def test_coil_at_a_fixed_gap_on_constant_voltage_matches_the_closed_form(V: float, R: float):
    # the armature cannot move (static friction far above any force), one coil is driven
    # by a reference it never reaches: the supply is on all the time at a fixed gap
    params = variant(friction__Fs=1e4, friction__Fc=1e4, magnet__Imax=100.0, coil__V=V,
                     coil__R=R)
    push = KeyOnLaw(K=0.0, law="paper", kickoff=Kickoff(1.0, 1e4, "open"))
    loop = DigitalLoop(params, push, options=DigitalOptions(rtol=1e-12, atol_i=1e-12))
    t_end = 6e-3
    tr = loop.run(t_end)
    assert tr.final["x"] == params.x0 and tr.final["i_upper"] == 0.0
    coil = CoilModel.from_params(params)
    L = float(coil.inductance(params["plant.xM"] - params.x0))
    exact = fixed_gap_coil_energy(V, R, L, t_end)
    m = tr.energy_marks
    assert tr.final["i_lower"] == pytest.approx(exact["current"], rel=1e-9)
    assert m["e_end"] == pytest.approx(exact["supply"], rel=1e-6)
    assert m["copper_end"] == pytest.approx(exact["copper"], rel=1e-6)
    # supply energy = copper loss + stored magnetic energy
    stored = 0.5 * L * tr.final["i_lower"] ** 2
    assert m["e_end"] - m["copper_end"] == pytest.approx(stored, rel=1e-6)


def test_the_closed_form_itself_balances():
    e = fixed_gap_coil_energy(12.0, 0.5, 1.5e-3, 4e-3)
    assert e["supply"] == pytest.approx(e["copper"] + e["stored"], rel=1e-14)
    # long after the rise: power V^2/R, current V/R
    late = fixed_gap_coil_energy(12.0, 0.5, 1.5e-3, 1.0)
    assert late["current"] == pytest.approx(24.0, rel=1e-12)


def test_a_run_split_in_two_calls_draws_the_same_supply_energy():
    params = variant(sensor__noise_std=0.0)
    law = KeyOnLaw.from_params(params)
    whole = DigitalLoop(params, law).run(0.03)
    loop = DigitalLoop(params, law)
    first = loop.run(0.0123)
    second = loop.run(0.03)
    assert second.energy_marks["e_start"] == first.energy_marks["e_end"]
    assert second.energy_marks["e_end"] == pytest.approx(whole.energy_marks["e_end"], rel=1e-6)
    assert second.energy_marks["copper_end"] == pytest.approx(
        whole.energy_marks["copper_end"], rel=1e-6)


def test_copper_loss_agrees_with_the_sampled_currents():
    params = variant(sensor__noise_std=0.0)
    tr = DigitalLoop(params, KeyOnLaw.from_params(params)).run(0.02, 400_001)
    p = params["coil.R"] * (tr.i_upper ** 2 + tr.i_lower ** 2)
    trapz = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(tr.t)))
    assert tr.energy_marks["copper_end"] == pytest.approx(trapz, rel=1e-4)
    # the supply gave at least the copper loss plus what is still stored in the coils
    assert tr.energy_marks["e_end"] > tr.energy_marks["copper_end"]


def test_ideal_actuator_draws_exactly_its_copper_loss():
    params = variant(sensor__noise_std=0.0)
    chain = DigitalChain.from_params(params, actuator="ideal")
    tr = DigitalLoop(params, KeyOnLaw.from_params(params), chain=chain).run(0.02)
    assert tr.energy_marks["e_end"] == pytest.approx(tr.energy_marks["copper_end"], rel=1e-12)


def test_phases_sum_to_the_whole_run():
    acc = phase_energy(0.5, 2.0, 2.7, 3.5, copper_J=2.0, peak_current_A=10.0,
                       peak_power_W=100.0, hold_window=0.01, basis="bench")
    assert acc.keyon_J + acc.landing_J + acc.hold_J == pytest.approx(acc.total_J, rel=1e-15)
    assert acc.hold_W == pytest.approx(80.0)
    never = phase_energy(0.0, math.nan, math.nan, 3.0, copper_J=1.0, peak_current_A=1.0,
                         peak_power_W=1.0, hold_window=0.0, basis="bench")
    assert never.keyon_J == 3.0 and never.landing_J == 0.0 and math.isnan(never.hold_W)
