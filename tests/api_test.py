"""The Python API (inpipe_design.api, re-exported by inpipe_design) and the flat calc exports."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

import inpipe_design as ip
from inpipe_design import calc
from inpipe_design.calc.spring import SpringCharacterization
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.drag import DragResult

ROOT = Path(__file__).resolve().parents[1]


def test_flat_api_is_reexported():
    for name in ("load_config", "run_design", "run_step", "DesignResult"):
        assert getattr(ip, name) is getattr(importlib.import_module("inpipe_design.api"), name)
        assert name in ip.__all__


def test_import_of_the_package_stays_light():
    code = "import sys, inpipe_design, inpipe_design.calc; print(sorted(m for m in ('pandas', 'sympy', " \
           "'matplotlib', 'scipy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert json.loads(out.replace("'", '"')) == []


def test_load_config_with_overrides_in_units():
    config = ip.load_config(overrides=["robot.mass=2600 g"])
    assert config.robot.mass == pytest.approx(2.6)
    with pytest.raises(ConfigError, match="robot.mass"):
        ip.load_config(overrides=["robot.mass=2.6 m"])


def test_run_design_runs_the_named_steps_and_what_they_need(tmp_cache):
    result = ip.run_design(steps=["spring"], figures=False)
    assert result.steps == ["drag", "spring"]
    assert isinstance(result.step("drag"), DragResult)
    spring = result.step("spring")
    assert isinstance(spring, SpringCharacterization)
    # The spring step works from the drag step's load (no number typed twice), read by attribute.
    assert spring.coupling.load_force_N == result.step("drag").load_force_N
    with pytest.raises(KeyError, match="did not run"):
        result.step("battery")


def test_margins_frame_matches_the_cli_json(cli, tmp_cache):
    result = ip.run_design(steps=["spring"], figures=False)
    frame = result.margins
    assert list(frame.columns[:8]) == ["step", "name", "value", "limit", "unit", "kind", "ratio", "passed"]
    document = json.loads(cli("spring", "--json").stdout)
    assert sorted(frame["name"]) == sorted(m["name"] for m in document["margins"])
    by_name = {m["name"]: m for m in document["margins"]}
    for row in frame.itertuples():
        assert row.value == pytest.approx(by_name[row.name]["value"], rel=1e-12)
    assert result.passed == bool(frame["passed"].all())


def test_run_step_and_unknown_steps(tmp_cache):
    step = ip.run_step(ip.load_config(), "drag")
    assert step.name == "drag" and isinstance(step.payload, DragResult)
    assert step.summary["drag_force_N"] == pytest.approx(18.0, rel=0.01)  # the paper's CFD drag, Fig. 7
    with pytest.raises(ConfigError, match="unknown step 'sprung'"):
        ip.run_design(steps=["sprung"])


def test_to_json_and_write_report(tmp_cache, tmp_path):
    result = ip.run_design(steps=["battery"])
    document = result.to_json()
    assert document["passed"] == result.passed
    # issue 11: the battery step needs drag and spring (the motor step comes after it, for the pack's supply)
    assert [p["name"] for p in document["pipeline"]] == ["drag", "spring", "battery"]
    files = result.write_report(tmp_path / "report", pdf=False)
    assert "results.json" in files and "discharge_curve.png" in files
    written = json.loads((tmp_path / "report" / "results.json").read_text())
    assert written["margins"] == document["margins"]


def test_calc_exports_follow_the_modules():
    modules = ["battery", "constants", "drag", "geometry", "materials", "motor", "pins", "spring",
               "spring_design", "steps", "traction", "water", "search", "spring_batch", "network"]
    expected = set()
    for name in modules:
        module = importlib.import_module(f"inpipe_design.calc.{name}")
        expected |= set(module.__all__)
        for public in module.__all__:
            assert getattr(calc, public) is getattr(module, public), public
    assert set(calc.__all__) == expected
    with pytest.raises(AttributeError):
        calc.no_such_function  # noqa: B018


@pytest.mark.slow
def test_notebook_walkthrough_example_runs(tmp_path, tmp_cache):
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "notebook_walkthrough.py"), str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "g_of_h.png").stat().st_size > 1000
    assert "passed=True" in proc.stdout  # the bundled paper design passes its static chain
