"""The standalone commands share the step cache of ``inpipe design`` (issue 14, item 4).

A hit is proven by making every step's run function raise: a command that still answers read every step from
the cache. Its output must be the output of the same command computed afresh (``--no-cache``).
"""

from __future__ import annotations

import dataclasses
import json
import shutil

import pytest
from typer.testing import CliRunner

from inpipe_design.cli.main import app
from inpipe_design.config import load_config
from inpipe_design.config.paths import cache_root
from inpipe_design.pipeline import design as registry
from inpipe_design.pipeline.cache import StepCache
from inpipe_design.pipeline.run import run_design

# One short scenario keeps the simulate step to a fraction of a second; the region map (no command here reads it)
# stays out of the design run.
SHORT = ["scenarios=[{name: short, phi0: 2 deg, psi0: -1 deg, velocity: 0.1 m/s, duration: 0.3 s}]",
         "region.in_design=false"]
SET = [arg for override in SHORT for arg in ("--set", override)]
COMMANDS = ["spring", "drag", "motor", "battery", "pid", "lqr", "derive", "simulate"]


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    """A private cache with the session's derived model copied in (the derivation is not what is tested)."""
    folder = tmp_path_factory.mktemp("shared-step-cache")
    model = cache_root() / "dynamics"
    if model.is_dir():
        shutil.copytree(model, folder / "dynamics")
    return folder


@pytest.fixture
def cache(cache_dir, monkeypatch):
    monkeypatch.setenv("INPIPE_CACHE_DIR", str(cache_dir))
    return cache_dir


def _invoke(*args: str):
    return CliRunner().invoke(app, [str(a) for a in args])


def _no_step_may_run(monkeypatch) -> None:
    def refuse(name):
        def run(*args, **kwargs):
            raise AssertionError(f"step {name} ran: it should have come from the step cache")
        return run

    steps = [dataclasses.replace(spec, run=refuse(spec.name)) for spec in registry.STEPS]
    monkeypatch.setattr(registry, "STEPS", steps)


@pytest.fixture
def designed(cache):
    """``inpipe design``'s steps of the short design, written to the cache through the design runner."""
    run_design(load_config(None, SHORT), cache=StepCache(), draw_figures=False)
    return cache


@pytest.mark.parametrize("command", COMMANDS)
def test_a_command_after_design_reads_every_step_from_the_cache(command, designed, monkeypatch):
    fresh_json = _invoke(command, *SET, "--json", "--no-cache")
    fresh_text = _invoke(command, *SET, "--no-cache")
    assert fresh_json.exit_code in (0, 1), fresh_json.output
    _no_step_may_run(monkeypatch)
    cached_json = _invoke(command, *SET, "--json")
    cached_text = _invoke(command, *SET)
    assert cached_json.exit_code == fresh_json.exit_code, cached_json.output
    assert json.loads(cached_json.stdout) == json.loads(fresh_json.stdout)
    assert cached_text.exit_code == fresh_text.exit_code
    assert cached_text.stdout == fresh_text.stdout


def test_no_cache_reads_nothing(designed, monkeypatch):
    _no_step_may_run(monkeypatch)
    refused = _invoke("lqr", *SET, "--json", "--no-cache")
    assert refused.exit_code == 3  # the refusing step ran: --no-cache did not read the cache
    assert "should have come from the step cache" in refused.output


def test_a_command_stores_its_steps_for_the_next_one(cache, tmp_path, monkeypatch):
    first = _invoke("pid", *SET, "--out", tmp_path / "first")
    assert first.exit_code in (0, 1), first.output
    _no_step_may_run(monkeypatch)
    again = _invoke("pid", *SET, "--out", tmp_path / "again")
    assert again.exit_code == first.exit_code, again.output
    names = sorted(p.name for p in (tmp_path / "first").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "again").iterdir())
    assert any(name.endswith(".png") for name in names)
    for name in names:  # the cached figures are the bytes drawn the first time
        assert (tmp_path / "first" / name).read_bytes() == (tmp_path / "again" / name).read_bytes(), name


def test_an_adhoc_scenario_runs_on_the_cached_upstream_steps(designed, monkeypatch):
    adhoc = ["--phi0", "3 deg", "--psi0", "0 deg", "--velocity", "0.1 m/s", "--duration", "0.2 s", "--json"]
    fresh = _invoke("simulate", *SET, *adhoc, "--no-cache")
    _no_step_may_run(monkeypatch)  # the ad-hoc run calls the simulation itself, on the cached upstream payloads
    cached = _invoke("simulate", *SET, *adhoc)
    assert cached.exit_code == fresh.exit_code, cached.output
    assert json.loads(cached.stdout) == json.loads(fresh.stdout)
