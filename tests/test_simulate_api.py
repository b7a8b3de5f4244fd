"""The public :func:`emva.simulate` entry point: inputs, samples and results."""

from __future__ import annotations

import numpy as np
import pytest
from _support import preset

import emva
from emva.simulate import EVENTS_FIRST


def test_uniform_samples_span_the_run() -> None:
    traj = emva.simulate(preset(), t_end=0.05, t_eval=101)
    np.testing.assert_allclose(traj.t, np.linspace(0.0, 0.05, 101))
    assert traj.x.shape == traj.v.shape == traj.u.shape == (101,)
    assert traj.x[0] == preset().x0 and traj.v[0] == 0.0
    assert traj.final["t"] == 0.05
    # the last sample is the final state
    assert traj.x[-1] == pytest.approx(traj.final["x"], abs=1e-12)
    assert traj.v[-1] == pytest.approx(traj.final["v"], abs=1e-9)


def test_applied_force_stays_within_the_coil_bounds() -> None:
    traj = emva.simulate(preset(), t_end=0.3, t_eval=3001)
    lo, hi = traj.force_bounds()
    assert np.all(traj.u >= lo - 1e-9) and np.all(traj.u <= hi + 1e-9)
    assert np.any(np.isclose(traj.u, lo)) or np.any(np.isclose(traj.u, hi))  # it saturates
    K = traj.control.K
    moving = (traj.t > traj.control.kickoff.end) & (traj.v != 0.0)
    unsat = moving & (np.abs(traj.u) < K - 1e-9)
    # below the bound the force is K sgn(v)
    np.testing.assert_allclose(traj.u[moving & ~unsat], K * np.sign(traj.v[moving & ~unsat]))


@pytest.mark.parametrize(("x_init", "v_init", "t_end"), [
    (0.01, 0.0, 0.1), (np.nan, 0.0, 0.1), (None, 200.0, 0.1), (None, 0.0, -1.0),
    (None, 0.0, np.inf),
])
def test_bad_run_inputs_raise_parameter_error(x_init: float | None, v_init: float,
                                              t_end: float) -> None:
    with pytest.raises(emva.ParameterError):
        emva.simulate(preset(), x_init=x_init, v_init=v_init, t_end=t_end)


def test_unsorted_samples_raise_parameter_error() -> None:
    with pytest.raises(emva.ParameterError):
        emva.simulate(preset(), t_end=0.01, t_eval=np.array([0.0, 0.005, 0.002]))


@pytest.mark.parametrize("t_eval", [
    [-0.01, 0.0, 0.001],  # before the start: was filled by extrapolating the first step
    [0.0, 0.005, 0.02],  # after the end: was silently dropped
    [0.0, np.nan, 0.001],  # not finite: dropped with every later sample
    [0.0, np.inf],
])
def test_sample_times_outside_the_run_are_refused(t_eval: list[float]) -> None:
    # Regression (fixed in 88e31b2): before, t_eval = [-0.01, 0, 0.001] gave
    # x = 0.22 m, v = -5570 m/s at t = -0.01 s, and a NaN truncated the samples.
    with pytest.raises(emva.ParameterError, match="t_eval"):
        emva.simulate(preset(), t_end=0.01, t_eval=np.array(t_eval))


def test_event_log_records_and_kinds_agree() -> None:
    traj = emva.simulate(preset(), t_end=0.12)
    records = traj.events.records()
    assert len(records) == len(traj.events) == traj.stats["events"]
    assert [r["kind"] for r in records] == traj.events.kind
    impacts = traj.events.of_kind("impact")
    assert len(impacts) > 0 and set(impacts.kind) == {"impact"}
    assert np.all(np.isin(impacts.x, [preset()["plant.x_min"], preset()["plant.x_max"]]))
    # impacts log the incoming velocity: towards the stop
    toward = np.where(impacts.x == preset()["plant.x_max"], impacts.v > 0, impacts.v < 0)
    assert np.all(toward)
    # turning points and sticks have v = 0
    assert np.all(traj.events.of_kind("turn", "stick").v == 0.0)


@pytest.mark.parametrize(("options", "status"), [
    (emva.SimulationOptions(max_steps=100), "max_steps"),
    (emva.SimulationOptions(max_events=10), "max_events"),
])
def test_a_bounded_run_reports_its_status(options: emva.SimulationOptions, status: str) -> None:
    traj = emva.simulate(preset(), t_end=0.5, options=options)
    assert traj.status == status and not traj.ok
    assert traj.final["t"] < 0.5
    assert traj.stats["steps"] + traj.stats["rejected"] <= options.max_steps
    assert len(traj.events) <= (options.max_events or EVENTS_FIRST)
