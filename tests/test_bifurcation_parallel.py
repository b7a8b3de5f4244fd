"""Local processes and dask.distributed give the results of a serial run."""

from __future__ import annotations

import numpy as np
import pytest

from emva import load_params
from emva.bifurcation import (
    DaskRunner,
    LocalRunner,
    OrbitOptions,
    SerialRunner,
    SweepOptions,
    bifurcation_analysis,
    make_runner,
    sweep,
)
from emva.bifurcation.table import COLUMNS
from emva.errors import EmvaInputError

OPTS = SweepOptions(kmin=13.0, kmax=15.0, dk=0.5, transient=0.05, samples=6)


def _same(a, b) -> None:
    assert len(a) == len(b) > 0
    for c in COLUMNS:
        assert np.array_equal(getattr(a, c), getattr(b, c)), c


@pytest.fixture(scope="module")
def serial():
    return sweep(load_params(), imax=[14.0, 18.0], options=OPTS, runner=SerialRunner())


def test_local_processes_match_serial(serial):
    with LocalRunner(2) as runner:
        par = sweep(load_params(), imax=[14.0, 18.0], options=OPTS, runner=runner)
    _same(serial.table, par.table)
    assert [(c.imax, c.direction) for c in par.chains] == [
        (14.0, "forward"), (14.0, "backward"), (18.0, "forward"), (18.0, "backward")]


def test_dask_cluster_matches_serial(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        with make_runner(scheduler=cluster.scheduler_address) as runner:
            assert isinstance(runner, DaskRunner) and runner.workers == 2
            par = sweep(load_params(), imax=[14.0, 18.0], options=OPTS, runner=runner)
            study = bifurcation_analysis(
                load_params(), sweep=None, runner=runner,
                orbits=OrbitOptions(separatrix_points=4, describing_points=3,
                                    equilibrium_checks=1))
    _same(serial.table, par.table)
    assert study.diagrams[0].landmarks["hopf"].K == 13.9


def test_runner_choices():
    assert isinstance(make_runner(1), SerialRunner)
    assert isinstance(make_runner(), LocalRunner)
    with pytest.raises(EmvaInputError, match="workers"):
        LocalRunner(0)
    with pytest.raises(EmvaInputError, match="cannot connect"):
        DaskRunner("tcp://127.0.0.1:1", timeout=1)
