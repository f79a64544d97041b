"""Serial, local processes and Dask give identical rows for the same spec and seed."""

from __future__ import annotations

import textwrap

import pandas as pd
import pytest

from inpipe_design.sweep.runner import run_sweep
from inpipe_design.sweep.spec import load_sweep_spec

SPEC = """
    steps: [spring]
    grid:
      robot.traction_per_wheel: {values: ["6 N"]}
      pipe.radius_max: {values: ["10 in", "12 in"]}
    montecarlo:
      samples: 5
      seed: 11
      method: latin_hypercube
      vary:
        pipe.friction_coefficient: {uniform: {low: 0.4, high: 0.9}}
        robot.mass: {normal: {mean: "2 kg", std: "0.2 kg"}}
    """


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "spec.yaml"
    path.write_text(textwrap.dedent(SPEC), encoding="utf-8")
    return load_sweep_spec(path)


@pytest.fixture(scope="module")
def serial(plan, tmp_path_factory):
    return run_sweep(plan, tmp_path_factory.mktemp("serial")).frame


def test_serial_has_feasible_and_infeasible_rows(serial):
    # 12 in is beyond the arm's reach (285 mm): those 5 rows carry an error, the other 5 are evaluated.
    assert len(serial) == 10
    assert serial["feasible"].sum() == 5 and (serial.loc[~serial["feasible"], "error"] != "").all()


def test_processes_identical_to_serial(plan, serial, tmp_path):
    frame = run_sweep(plan, tmp_path, executor="processes", workers=2, chunk_size=2).frame
    pd.testing.assert_frame_equal(frame, serial)


def test_dask_scheduler_address_identical_to_serial(plan, serial, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        frame = run_sweep(plan, tmp_path, executor="dask", scheduler=cluster.scheduler_address, chunk_size=3).frame
    pd.testing.assert_frame_equal(frame, serial)


def test_dask_own_local_cluster_identical_to_serial(plan, serial, tmp_path):
    # No address: the sweep starts (and stops) its own LocalCluster of worker processes.
    frame = run_sweep(plan, tmp_path, executor="dask", workers=1, chunk_size=4).frame
    pd.testing.assert_frame_equal(frame, serial)


@pytest.mark.slow  # a fresh derivation
def test_symbolic_model_is_derived_once_not_per_worker(tmp_path, tmp_cache, monkeypatch):
    """Empty cache: the parent derives the model once (at the first point) before dispatch; workers only load it."""
    monkeypatch.setenv("INPIPE_DYNAMICS_CACHE_DIR", str(tmp_cache / "dynamics"))  # not the session's derived model
    import inpipe_design.sweep.runner as runner_module
    from inpipe_design.dynamics import cache as model_cache
    from inpipe_design.pipeline.design import STEP_ORDER

    if "dynamics" not in STEP_ORDER:
        pytest.skip("no dynamics step registered")
    spec = tmp_path / "dyn.yaml"
    spec.write_text(textwrap.dedent("""
        steps: [dynamics]
        grid:
          robot.mass: {values: ["1.9 kg", "2.1 kg"]}
        """), encoding="utf-8")
    plan = load_sweep_spec(spec)
    entry = model_cache.entry_path(model_cache.model_key())
    assert not entry.exists()
    seen = {}
    real_evaluate = runner_module.evaluate_chunk

    def evaluate_and_remember(context, points):
        rows = real_evaluate(context, points)
        seen.setdefault("inode", entry.stat().st_ino)  # the derivation's cache entry, written by the parent
        return rows

    monkeypatch.setattr(runner_module, "evaluate_chunk", evaluate_and_remember)
    frame = run_sweep(plan, tmp_path / "processes", executor="processes", workers=2, chunk_size=1).frame
    assert entry.stat().st_ino == seen["inode"]  # no worker derived and rewrote it
    assert list(entry.parent.glob("model_*.py")) == [entry]
    assert frame["feasible"].all()
    pd.testing.assert_frame_equal(frame, run_sweep(plan, tmp_path / "serial").frame)
