"""Progress of the simulation scenarios in ``inpipe design`` (issue 15): shown on a terminal, quiet with -q, off
when stdout is not a terminal; the simulate step reports the simulated time of each batch of scenarios.
"""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from design_support import ProgressRecorder
from rich.console import Console

from inpipe_design.cli.design_cmd import SimulationBar, simulation_progress
from inpipe_design.config import load_config
from inpipe_design.config.schema_control import Scenario
from inpipe_design.pipeline.simulate import run_simulate
from inpipe_design.sim import progress as sim_progress

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"


class _Stream(io.StringIO):
    def __init__(self, tty: bool):
        super().__init__()
        self.tty = tty

    def isatty(self) -> bool:
        return self.tty


def test_bar_only_on_a_terminal_and_not_quiet():
    assert isinstance(simulation_progress(quiet=False, as_json=False, stdout=_Stream(True)), SimulationBar)
    assert simulation_progress(quiet=True, as_json=False, stdout=_Stream(True)) is None
    assert simulation_progress(quiet=False, as_json=True, stdout=_Stream(True)) is None
    assert simulation_progress(quiet=False, as_json=False, stdout=_Stream(False)) is None


def test_the_simulate_step_reports_simulated_time_per_batch(paper_upstream):
    done = paper_upstream
    # one process: a stage per batch (side by side, tests/sim_parallel_test.py, the batches share one stage)
    config = load_config(PAPER, ["simulation.workers=1"])
    scenarios = [Scenario(name="a", phi0="-2 deg", psi0="1 deg", velocity="0.1 m/s", duration="0.3 s"),
                 Scenario(name="b", phi0="0 deg", psi0="0 deg", velocity="0.1 m/s", duration="0.2 s")]
    recorder = ProgressRecorder()
    with sim_progress.reporting(recorder):
        run_simulate(config, done["drag"].payload, done["dynamics"].payload, done["lqr"].payload,
                     done["pid"].payload, done["battery"].payload, scenarios=scenarios)
    begins = [e for e in recorder.events if e[0] == "begin"]
    assert [(b[2]) for b in begins] == pytest.approx([0.3, 0.2])  # one batch per duration
    assert "a" in begins[0][1] and "b" in begins[1][1]
    assert recorder.events.count(("end",)) == 2
    advances = [e[1] for e in recorder.events if e[0] == "advance"]
    assert max(advances) == pytest.approx(0.3) and pytest.approx(0.2) in advances  # each batch to its end
    # without a reporter nothing is sent anywhere (and nothing fails)
    sim_progress.advance(1.0)


def test_bar_draws_the_scenarios_and_the_simulated_time():
    stream = io.StringIO()
    bar = SimulationBar(Console(file=stream, force_terminal=True, width=120))
    bar.begin("7 scenarios (sim-0.12, exp-1)", 10.0)
    bar.advance(5.0)
    bar.progress.refresh()
    bar.end()
    text = stream.getvalue()
    assert "simulate 7 scenarios" in text and "s simulated" in text
