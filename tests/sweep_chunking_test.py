"""A sweep point's row does not depend on the chunk it ran in, and two sweeps into one folder do not collide.

The integrator's batch facts (fastest mode, batch size, evaluation counts: ``sim.batch_facts``) describe the batch a
point was integrated in; with ``--chunk-size 1`` and ``2`` the rows must be equal, value for value. Two identical
sweeps started together into one ``--out`` both finish, and the folder holds one result per point.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pandas as pd
import pytest

from inpipe_design.sim.batch_facts import BATCH_FACTS
from inpipe_design.sweep.runner import run_sweep
from inpipe_design.sweep.spec import load_sweep_spec
from inpipe_design.sweep.store import PointStore

SIMULATED = """
    name: chunking
    steps: [simulate]
    set:
      scenarios: [{name: short, phi0: "-2 deg", psi0: "1 deg", velocity: "0.1 m/s", duration: "0.1 s"}]
    grid:
      scenarios.0.phi0: {values: ["-2 deg", "3 deg"]}
    """

ALGEBRAIC = """
    name: twice
    steps: [spring]
    grid:
      robot.mass: {values: ["1.5 kg", "2.0 kg", "2.5 kg"]}
      pipe.friction_coefficient: {values: [0.6, 0.8]}
    """


def _plan(tmp_path, text):
    path = tmp_path / "spec.yaml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return load_sweep_spec(path), path


def test_a_points_row_is_the_same_in_any_chunk(tmp_path, shared_cache):
    plan, _ = _plan(tmp_path, SIMULATED)
    alone = run_sweep(plan, tmp_path / "one", chunk_size=1).frame
    together = run_sweep(plan, tmp_path / "two", chunk_size=2).frame
    assert not [c for c in alone.columns if c.rsplit(".", 1)[-1] in BATCH_FACTS and ".integrator." in c]
    assert any(".integrator." in c for c in alone.columns)  # the run's own integrator facts stay
    pd.testing.assert_frame_equal(alone, together)


def test_results_written_while_another_writer_writes_them_both_land(tmp_path, monkeypatch):
    """The results files go through temporary names of their own: a second writer in the middle of the first
    (as two sweeps into one folder) cannot take the first one's temporary file away."""
    from inpipe_design.sweep import store

    frame = pd.DataFrame({"point_index": [0, 1], "passed": [True, False]})
    real = pd.DataFrame.to_parquet
    nested = []

    def to_parquet(self, path, **kwargs):
        real(self, path, **kwargs)
        if not nested:  # the other sweep finishes while this one is between writing and renaming
            nested.append("started")
            nested.append(store.write_results(frame.iloc[::-1], tmp_path, csv=True))

    monkeypatch.setattr(pd.DataFrame, "to_parquet", to_parquet)
    store.write_results(frame, tmp_path, csv=True)
    assert nested and pd.read_parquet(tmp_path / "results.parquet")["point_index"].tolist() == [0, 1]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv", "results.parquet"]


def test_chunks_written_by_two_stores_into_one_folder_are_both_kept(tmp_path):
    row = {"feasible": True, "passed": True, "failed_margins": "", "error": ""}
    with PointStore(tmp_path) as first, PointStore(tmp_path) as second:  # both start from the same sequence
        first.append([{**row, "point_id": "a"}])
        second.append([{**row, "point_id": "b"}])
    assert set(PointStore(tmp_path).load()) == {"a", "b"}


@pytest.mark.slow
def test_two_identical_sweeps_into_one_folder_both_finish(tmp_path, tmp_cache):
    _, spec = _plan(tmp_path, ALGEBRAIC)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "inpipe_design", "sweep", str(spec), "--out", str(out), "--quiet", "--csv"]
    runs = [subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for _ in range(2)]
    results = [(run.wait(timeout=120), run.stderr.read()) for run in runs]
    for code, stderr in results:
        assert code in (0, 1) and "Traceback" not in stderr, stderr
    assert len(PointStore(out).load()) == 6
    assert len(pd.read_parquet(out / "results.parquet")) == 6 == len(pd.read_csv(out / "results.csv"))
    assert not [p.name for p in out.rglob("*.tmp")]  # no temporary file left behind


pytestmark = pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")


def test_a_folder_of_someone_elses_files_is_not_a_sweep_folder(tmp_path):
    """Nothing the sweep did not write is overwritten: a folder of other files is refused before any point runs;
    a folder the sweep marked, or one holding an earlier version's store, is its own."""
    from inpipe_design.errors import ConfigError
    from inpipe_design.sweep.store import LEGACY_STORE_NAME, SWEEP_MARKER

    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "results.csv").write_text("my own table", encoding="utf-8")
    with pytest.raises(ConfigError, match="not a sweep folder"):
        PointStore(theirs)
    assert sorted(p.name for p in theirs.iterdir()) == ["results.csv"]
    assert (theirs / "results.csv").read_text(encoding="utf-8") == "my own table"
    PointStore(tmp_path / "new")
    assert (tmp_path / "new" / SWEEP_MARKER).is_file()
    earlier = tmp_path / "earlier"
    earlier.mkdir()
    (earlier / LEGACY_STORE_NAME).write_text("", encoding="utf-8")
    (earlier / "results.csv").write_text("", encoding="utf-8")
    PointStore(earlier)  # an earlier version's sweep folder, resumed
    assert (earlier / SWEEP_MARKER).is_file()
