"""Local processes and dask.distributed give the results of a serial run."""

from __future__ import annotations

import numpy as np
import pytest

from emva import load_params
from emva.bifurcation import OrbitOptions, SweepOptions, bifurcation_analysis, sweep
from emva.bifurcation.table import COLUMNS
from emva.errors import EmvaInputError
from emva.progress import Progress
from emva.runner import DaskRunner, LocalRunner, SerialRunner, make_runner

OPTS = SweepOptions(kmin=13.0, kmax=15.0, dk=0.5, transient=0.05, samples=6)


def _same(a, b) -> None:
    assert len(a) == len(b) > 0
    for c in COLUMNS:
        assert np.array_equal(getattr(a, c), getattr(b, c)), c


def _square(x: int) -> int:
    return x * x


def _fail_on_three(x: int) -> int:
    if x == 3:
        raise ValueError("three")
    return x


@pytest.fixture(scope="module")
def serial():
    return sweep(load_params(), imax=[14.0, 18.0], options=OPTS, runner=SerialRunner())


def test_local_processes_match_serial(serial):
    with LocalRunner(2) as runner:
        par = sweep(load_params(), imax=[14.0, 18.0], options=OPTS, runner=runner)
    _same(serial.table, par.table)
    assert [(c.imax, c.direction) for c in par.chains] == [
        (14.0, "forward"), (14.0, "backward"), (18.0, "forward"), (18.0, "backward")]


def test_map_keeps_order_and_completed_gives_every_index():
    items = list(range(12))
    for runner in (SerialRunner(), LocalRunner(2)):
        with runner:
            assert runner.map(_square, items, stage="squares") == [i * i for i in items]
            got = dict(runner.completed(_square, items))
            assert got == {i: i * i for i in items}


def test_a_failing_task_stops_the_batch_and_the_pool():
    runner = LocalRunner(2)
    with pytest.raises(ValueError, match="three"), runner:
        runner.map(_fail_on_three, range(8))
    assert runner._pool is None  # terminated, not left running


def test_dask_cluster_matches_serial(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        progress = Progress(quiet=True)
        with make_runner(scheduler=cluster.scheduler_address, progress=progress) as runner:
            assert isinstance(runner, DaskRunner) and runner.workers == 2
            par = sweep(load_params(), imax=[14.0, 18.0], options=OPTS, runner=runner)
            study = bifurcation_analysis(
                load_params(), sweep=None, runner=runner,
                orbits=OrbitOptions(separatrix_points=4, describing_points=3,
                                    equilibrium_checks=1))
            assert runner.map(_square, range(5)) == [0, 1, 4, 9, 16]
    _same(serial.table, par.table)
    assert study.diagrams[0].landmarks["hopf"].K == 13.9
    # progress counted from the completed futures: every stage timed
    assert {"sweeps", "bifurcation", "return map/landmarks", "tasks"} <= set(
        progress.timings)


def test_runner_choices():
    assert isinstance(make_runner(1), SerialRunner)
    assert isinstance(make_runner(), LocalRunner)
    for bad in (0, -2):
        with pytest.raises(EmvaInputError, match="workers"):
            make_runner(bad)
        with pytest.raises(EmvaInputError, match="workers"):
            LocalRunner(bad)
    with pytest.raises(EmvaInputError, match="cannot connect"):
        DaskRunner("tcp://127.0.0.1:1", timeout=1)
    with pytest.raises(EmvaInputError, match="cannot connect"):
        DaskRunner("not an address", timeout=1)


@pytest.mark.parametrize("command", [
    ["keyon", "--K", "20", "21"], ["tune", "--imax", "18"], ["bifurcation", "--no-sweep"],
    ["portrait", "--K", "20"], ["robustness", "corners"], ["sensitivity"],
    ["report", "--quick"], ["identify", "free.csv"],
])
@pytest.mark.parametrize("workers", ["0", "-2"])
def test_workers_below_one_is_one_line_and_exit_2(command, workers, capsys):
    from emva.cli import main

    with pytest.raises(SystemExit) as exc:
        main([*command, "--workers", workers])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--workers" in err[0] and "at least 1" in err[0]


def test_an_unreachable_scheduler_is_one_line_before_any_work(tmp_path, capsys):
    from emva.cli import main

    dist = tmp_path / "d.toml"
    dist.write_text("[friction.Fc]\ndist = 'uniform'\nrel = 0.2\n")
    out = tmp_path / "mc.parquet"
    assert main(["robustness", "montecarlo", str(dist), "--scheduler", "tcp://127.0.0.1:1",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [err[0]] and err[0].startswith("emva: error: --scheduler tcp://127.0.0.1:1")
    assert not out.exists() and not (tmp_path / "mc.parquet.partial").exists()
    assert main(["bifurcation", "--no-sweep", "--scheduler", "nonsense"]) == 2
    assert "--scheduler nonsense: cannot connect" in capsys.readouterr().err


def _slow(x: int) -> int:
    import time

    time.sleep(0.2)
    return x


def test_dask_counts_completed_futures_and_an_interrupt_cancels_the_rest():
    import io

    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        stream = io.StringIO()
        with make_runner(scheduler=cluster.scheduler_address,
                         progress=Progress(stream)) as runner:
            assert runner.map(_square, range(6), stage="squares") == [i * i for i in range(6)]
        assert "[squares] 6/6 done" in stream.getvalue()
        runner = make_runner(scheduler=cluster.scheduler_address)
        with pytest.raises(KeyboardInterrupt), runner:
            for _ in runner.completed(_slow, range(40)):
                raise KeyboardInterrupt
        assert runner._client is None  # closed
        client = distributed.Client(cluster.scheduler_address)
        try:
            # the 39 pending tasks were cancelled, not left to run
            processing = client.run_on_scheduler(lambda dask_scheduler: len(
                [t for t in dask_scheduler.tasks.values() if t.state != "released"]))
            assert processing == 0
        finally:
            client.close()
