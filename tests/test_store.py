"""The resumable Parquet store: finished chunks are kept, a run with other
inputs starts over, a damaged chunk is computed again; bifurcation sweeps
resume from it."""

from __future__ import annotations

import numpy as np
import pytest

from emva import load_params
from emva.bifurcation import OrbitOptions, SweepOptions, bifurcation_analysis
from emva.bifurcation.table import COLUMNS, PoincareTable
from emva.errors import EmvaInputError
from emva.progress import Progress
from emva.runner import SerialRunner
from emva.store import Chunk, ChunkStore

pytest.importorskip("pyarrow")

RUN = {"params": "abc", "seed": 1, "options": {"dk": 0.5}}


def _chunk(i: int) -> Chunk:
    return Chunk({"sample": np.arange(3) + 3 * i, "x": np.linspace(0, 1, 3) * i,
                  "kind": np.asarray(["turn", "rest", "turn"], dtype=object)}, {"i": i})


def test_chunks_are_kept_then_joined_and_read_back(tmp_path):
    path = tmp_path / "r.parquet"
    s = ChunkStore(path, RUN)
    assert s.load() == {}
    s.save("a", _chunk(0))
    s.save("b", _chunk(1))
    again = ChunkStore(path, RUN).load()
    assert sorted(again) == ["a", "b"] and again["b"].meta == {"i": 1}
    np.testing.assert_array_equal(again["b"].columns["x"], _chunk(1).columns["x"])
    assert list(again["a"].columns["kind"]) == ["turn", "rest", "turn"]
    with pytest.raises(EmvaInputError, match="not finished"):
        ChunkStore(path, RUN).finish(["a", "b", "c"])
    ChunkStore(path, RUN).finish(["b", "a"])
    assert path.is_file() and not s.parts.exists()
    whole = ChunkStore(path, RUN).load()
    assert sorted(whole) == ["a", "b"] and whole["a"].meta == {"i": 0}
    np.testing.assert_array_equal(whole["a"].columns["sample"], [0, 1, 2])


def test_other_inputs_start_over_with_a_notice(tmp_path):
    path = tmp_path / "r.parquet"
    s = ChunkStore(path, RUN)
    s.save("a", _chunk(0))
    other = ChunkStore(path, RUN | {"seed": 2})
    assert other.load() == {}
    assert "seed" in other.notice and "starting over" in other.notice
    other.save("a", _chunk(5))
    other.finish(["a"])
    back = ChunkStore(path, RUN)  # the finished file is of the seed-2 run
    assert back.load() == {} and "seed" in back.notice


def test_a_damaged_chunk_is_computed_again(tmp_path):
    path = tmp_path / "r.parquet"
    s = ChunkStore(path, RUN)
    s.save("a", _chunk(0))
    s.save("b", _chunk(1))
    (s.parts / "b.parquet").write_bytes(b"not parquet")
    assert sorted(ChunkStore(path, RUN).load()) == ["a"]
    path.write_text("neither")  # a foreign file at the final path
    fresh = ChunkStore(path, RUN)
    assert sorted(fresh.load()) == ["a"] and "not a result" in fresh.notice


def test_bifurcation_sweeps_resume_from_the_store(tmp_path):
    params = load_params()
    sweep = SweepOptions(kmin=13.0, kmax=15.0, dk=0.5, transient=0.05, samples=6)
    orbits = OrbitOptions(separatrix_points=4, describing_points=3, equilibrium_checks=1)
    path = tmp_path / "points.parquet"
    first = bifurcation_analysis(params, sweep=sweep, orbits=orbits, store=path)
    table = PoincareTable.read(path)
    for c in COLUMNS:
        assert np.array_equal(getattr(table, c), getattr(first.table, c)), c
    progress = Progress(quiet=True)
    again = bifurcation_analysis(params, sweep=sweep, orbits=orbits, store=path,
                                 runner=SerialRunner(progress))
    assert "sweeps" not in progress.timings  # no sweep was run again
    assert "return map/landmarks" in progress.timings
    assert again.to_dict() == first.to_dict()
    # other sweep options: the store starts over
    progress = Progress(quiet=True)
    bifurcation_analysis(params, sweep=SweepOptions(kmin=13.0, kmax=14.0, dk=0.5,
                                                    transient=0.05, samples=6),
                         orbits=orbits, store=path, runner=SerialRunner(progress))
    assert "sweeps" in progress.timings
    assert PoincareTable.read(path).K.max() == 14.0
