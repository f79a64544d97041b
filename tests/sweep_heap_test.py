"""The sweep keeps the garbage collector off its finished rows, and leaves the collector as it found it."""

from __future__ import annotations

import gc
import textwrap
import weakref

import pytest

from inpipe_design.sweep.heap import FinishedRows
from inpipe_design.sweep.runner import run_sweep
from inpipe_design.sweep.spec import load_sweep_spec


class _Node:
    pass


@pytest.fixture
def unfrozen():
    if gc.get_freeze_count() or not gc.isenabled():
        pytest.skip("the test process has frozen objects or no collector")
    yield
    assert gc.get_freeze_count() == 0


def test_keep_collects_a_chunks_garbage_then_freezes_the_rest(unfrozen):
    with FinishedRows() as kept:
        assert kept.active
        cycle = _Node()
        cycle.itself = cycle
        dead = weakref.ref(cycle)
        row = {"output.x_N": 1.0}
        del cycle
        kept.keep()
        assert dead() is None  # unreachable: collected, never frozen
        assert gc.get_freeze_count() > 0 and not gc.is_tracked(1.0)
        assert row == {"output.x_N": 1.0}
    assert gc.get_freeze_count() == 0


def test_objects_frozen_by_someone_else_stay_frozen(unfrozen):
    gc.freeze()
    try:
        frozen = gc.get_freeze_count()
        with FinishedRows() as kept:
            assert not kept.active
            kept.keep()
            assert gc.get_freeze_count() == frozen
        assert gc.get_freeze_count() == frozen
    finally:
        gc.unfreeze()


def test_a_sweep_leaves_nothing_frozen(unfrozen, tmp_path):
    path = tmp_path / "spec.yaml"
    path.write_text(textwrap.dedent("""
        steps: [spring]
        grid:
          robot.mass: {values: ["1.6 kg", "2.4 kg", "3 kg"]}
        """), encoding="utf-8")
    outcome = run_sweep(load_sweep_spec(path), tmp_path / "out")
    assert outcome.points == 3 and outcome.frame["feasible"].all()
