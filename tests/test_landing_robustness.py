"""Monte Carlo of the landing: seeded draws, the probability and its band."""

from __future__ import annotations

import numpy as np
import pytest
from _support import preset

from emva.errors import ParameterError
from emva.landing_robustness import landing_monte_carlo, wilson_band


def test_wilson_band_closed_forms():
    assert wilson_band(0, 10)[0] == 0.0 and wilson_band(10, 10)[1] == 1.0
    lo, hi = wilson_band(95, 100)
    assert lo < 0.95 < hi and hi - lo < 0.1
    # symmetric in k <-> n - k
    a, b = wilson_band(3, 40)
    c, d = wilson_band(37, 40)
    assert a == pytest.approx(1 - d) and b == pytest.approx(1 - c)


def test_ideal_landings_over_drawn_valves_are_seeded_and_soft():
    first = landing_monte_carlo(preset(), 6, seed=3, digital=False)
    again = landing_monte_carlo(preset(), 6, seed=3, digital=False)
    assert np.array_equal(first.v_contact, again.v_contact, equal_nan=True)
    assert first.samples["coil.V"].min() >= 10 and first.samples["coil.V"].max() <= 14
    assert np.all(first.samples["friction.Fs"] >= first.samples["friction.Fc"])
    ratio = first.samples["plant.k"] / preset()["plant.k"]
    assert np.all(np.abs(ratio - 1) <= 0.05)
    # the ideal soft landing holds on every drawn valve of the preset
    assert first.soft.all() and first.probability == 1.0
    assert np.nanmax(first.v_contact) <= 0.02
    d = first.to_dict()
    assert d["n"] == 6 and d["band_95"][1] == 1.0


def test_a_smaller_run_is_the_prefix_of_a_larger_one():
    # the draws are made valve by valve: the first valves of a large run are those of a
    # small one (before, each key's n values were drawn in turn and every n drew others)
    small = landing_monte_carlo(preset(), 3, seed=5, digital=False)
    large = landing_monte_carlo(preset(), 7, seed=5, digital=False)
    for key, values in small.samples.items():
        assert np.array_equal(values, large.samples[key][:3])
    assert np.array_equal(small.v_contact, large.v_contact[:3], equal_nan=True)


def test_bad_ranges_are_refused():
    with pytest.raises(ParameterError, match="friction"):
        landing_monte_carlo(preset(), 2, friction=1.5, digital=False)
    with pytest.raises(ParameterError, match="supply"):
        landing_monte_carlo(preset(), 2, supply=(14.0, 10.0), digital=False)
