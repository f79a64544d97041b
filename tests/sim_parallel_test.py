"""sim.parallel: the simulate step's scenario batches side by side in forked processes.

The independent reference is the serial loop (``simulation.workers: 1``): every batch integrated one after
another in this process. Side by side the traces must be the same numbers (each batch is integrated by the same
code on the same inputs; only the process differs), the failing batch must still be named, and a process that
cannot fork safely must fall back to the serial loop.
"""

from __future__ import annotations

import json
import threading
from pathlib import Path

import numpy as np
import pytest
from design_support import ProgressRecorder

from inpipe_design.config import load_config
from inpipe_design.config.schema_control import Scenario
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.simulate import run_simulate
from inpipe_design.sim import parallel
from inpipe_design.sim import progress as sim_progress

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"

# Three batches (three durations), one of two runs: short, so the test stays cheap.
SCENARIOS = [Scenario(name="a", phi0="-2 deg", psi0="1 deg", velocity="0.1 m/s", duration="0.4 s"),
             Scenario(name="b", phi0="3 deg", psi0="-2 deg", velocity="0.2 m/s", duration="0.4 s"),
             Scenario(name="c", phi0="0 deg", psi0="2 deg", velocity="0.1 m/s", duration="0.3 s"),
             Scenario(name="d", phi0="-4 deg", psi0="0 deg", velocity="0.35 m/s", duration="0.25 s")]

needs_fork = pytest.mark.skipif(not parallel.fork_allowed(), reason="this process cannot fork safely")


@pytest.fixture(scope="module")
def done(paper_upstream):
    return paper_upstream


def _simulate(done, workers):
    config = load_config(PAPER, [f"simulation.workers={workers}"])
    return run_simulate(config, done["drag"].payload, done["dynamics"].payload, done["lqr"].payload,
                        done["pid"].payload, done["battery"].payload, scenarios=SCENARIOS, with_trace=True)


@needs_fork
def test_side_by_side_gives_the_serial_traces(done, monkeypatch):
    calls = []
    original = parallel.integrate_batches

    def spy(*args, **kwargs):
        calls.append(kwargs["workers"])
        return original(*args, **kwargs)

    monkeypatch.setattr(parallel, "integrate_batches", spy)
    serial = _simulate(done, 1)
    assert calls == []  # one process: the serial loop
    side = _simulate(done, 2)
    assert calls == [2]  # three batches on two processes
    for one, other in zip(serial.summary["scenarios"], side.summary["scenarios"], strict=True):
        assert one["name"] == other["name"]
        assert set(one["trace"]) == set(other["trace"])
        for key in one["trace"]:  # every column, bit for bit (NaN where both are NaN)
            np.testing.assert_array_equal(one["trace"][key], other["trace"][key])
        assert json.dumps(one["metrics"]) == json.dumps(other["metrics"])
    assert json.dumps([m.to_dict() for m in serial.margins]) == json.dumps([m.to_dict() for m in side.margins])


def test_the_traces_carry_the_named_columns(done):
    # guards the comparison above: it must compare real columns, not skip them all
    trace = _simulate(done, 1).summary["scenarios"][0]["trace"]
    assert len(trace) >= 10 and "t_s" in trace
    assert any(key.startswith("phi") for key in trace) and any(key.startswith("psi") for key in trace)


@needs_fork
def test_side_by_side_reports_one_stage_to_its_end(done):
    recorder = ProgressRecorder()
    with sim_progress.reporting(recorder):
        _simulate(done, 2)
    begins = [e for e in recorder.events if e[0] == "begin"]
    assert len(begins) == 1 and begins[0][2] == pytest.approx(0.4 + 0.3 + 0.25)
    assert "4 scenarios in 3 batches on 2 processes" in begins[0][1]
    advances = [e[1] for e in recorder.events if e[0] == "advance"]
    assert advances[-1] == pytest.approx(0.95) and len(advances) == 3


def _engine(setup, batch, open_loop=False):
    """A stand-in integrator: batch 'bad' cannot be carried (as a disturbance above Nyquist)."""
    if batch == "bad":
        raise ValueError("bandwidth above the Nyquist frequency")
    return (setup, batch, open_loop)


@needs_fork
def test_a_failing_batch_comes_back_as_its_error():
    tasks = [("s0", "ok"), ("s1", "bad"), ("s2", "ok")]
    out = parallel.integrate_batches(tasks, _engine, workers=2, costs=[1.0, 2.0, 3.0])
    assert out[0] == ("s0", "ok", False) and out[2] == ("s2", "ok", False)
    assert isinstance(out[1], ValueError) and "Nyquist" in str(out[1])


def test_the_serial_loop_stops_at_the_failing_batch():
    out = parallel.integrate_batches([("s0", "bad"), ("s1", "ok")], _engine, workers=1)
    assert isinstance(out[0], ValueError) and out[1] is None


def test_a_threaded_process_runs_the_batches_in_turn(monkeypatch):
    stop = threading.Event()
    worker = threading.Thread(target=stop.wait)
    worker.start()
    try:
        assert not parallel.fork_allowed()
        forked = []
        monkeypatch.setattr(parallel, "ProcessPoolExecutor", lambda *a, **k: forked.append(1))
        out = parallel.integrate_batches([("s0", "ok"), ("s1", "ok")], _engine, workers=2)
        assert forked == [] and out == [("s0", "ok", False), ("s1", "ok", False)]
    finally:
        stop.set()
        worker.join()


def test_workers_are_bounded_by_the_batches_and_the_cores(monkeypatch):
    monkeypatch.setattr(parallel, "available_cores", lambda: 2)
    assert parallel.resolve_workers("auto", 5) == 2
    assert parallel.resolve_workers("auto", 1) == 1
    assert parallel.resolve_workers(8, 3) == 3
    assert parallel.resolve_workers(1, 5) == 1


@pytest.mark.parametrize("value", ["0", "257", "true", "1.5", "abc", '"2"', "-1"])
def test_hostile_worker_counts_are_refused_naming_the_key(value):
    with pytest.raises(ConfigError, match=r"simulation\.workers.*'auto' or a whole number of processes from 1 to 256"):
        load_config(PAPER, [f"simulation.workers={value}"])


def test_a_config_error_names_the_failing_scenario_batch_side_by_side(done, monkeypatch):
    def refuse(setup, batch, open_loop=False):
        raise ValueError("bandwidth above the Nyquist frequency")

    monkeypatch.setattr("inpipe_design.pipeline.simulate.simulate_batch", refuse)
    config = load_config(PAPER, ["simulation.workers=2"])
    with pytest.raises(ConfigError, match=r"scenarios \(a\)\.disturbance: bandwidth"):
        run_simulate(config, done["drag"].payload, done["dynamics"].payload, done["lqr"].payload,
                     done["pid"].payload, done["battery"].payload, scenarios=SCENARIOS)


def test_the_worker_count_does_not_change_the_step_cache_key():
    from inpipe_design.pipeline.design import step_cache_key

    keys = {workers: step_cache_key(load_config(PAPER, [f"simulation.workers={workers}"]), "simulate")
            for workers in ("auto", 1, 2)}
    assert len(set(keys.values())) == 1
    assert step_cache_key(load_config(PAPER, ["simulation.fixed_step=4 ms"]), "simulate") != keys[1]


class _ThreadedDisplay(ProgressRecorder):
    """A display with a refresh thread, like rich's Progress: started at ``begin``."""

    def __init__(self):
        super().__init__()
        self.stop = threading.Event()
        self.thread = None

    def begin(self, label, total):
        super().begin(label, total)
        self.thread = threading.Thread(target=self.stop.wait, daemon=True)
        self.thread.start()

    def end(self):
        super().end()
        self.stop.set()
        self.thread.join()


@needs_fork
def test_a_display_thread_started_by_the_stage_does_not_stop_the_fork(done, monkeypatch):
    calls = []
    original = parallel.fork_allowed
    monkeypatch.setattr(parallel, "fork_allowed", lambda: calls.append(original()) or calls[-1])
    display = _ThreadedDisplay()
    with sim_progress.reporting(display):
        _simulate(done, 2)
    assert calls and all(calls)  # checked before the display's thread started
    assert len([e for e in display.events if e[0] == "begin"]) == 1
