"""Optimization specs: constraints that always hold, no constraints, non-finite bounds, an empty verify list and
bounds the design file refuses give the right answer or one line of bad input before any search."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from inpipe_design.errors import ConfigError
from inpipe_design.optimize.evaluate import _to_candidate
from inpipe_design.optimize.spec import OutputBound, load_optimize_spec

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "configs" / "paper.yaml"
OUTPUT = "spring.stiffness_chosen_N_per_m"


def _spec(tmp_path: Path, **body) -> Path:
    full = {"base": str(PAPER), "variables": {"spring.stiffness": {"low": "20 kN/m", "high": "80 kN/m"}},
            "objective": {"minimize": OUTPUT}, "steps": ["spring"], "verify": "none", **body}
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(full, sort_keys=False), encoding="utf-8")
    return path


def _candidate(value: float, *, low=None, high=None, patterns=()):
    context = SimpleNamespace(margin_patterns=tuple(patterns), output_bounds=(OutputBound(OUTPUT, low, high),)
                              if low is not None or high is not None else (), objective=OUTPUT)
    return _to_candidate(context, {}, {f"output.{OUTPUT}": value})


_finite = st.floats(-1e6, 1e6, allow_nan=False)


@settings(max_examples=80, deadline=None)
@given(value=_finite, bound=_finite)
def test_an_output_bound_holds_exactly_when_the_output_is_on_its_side(value, bound):
    assert _candidate(value, low=bound).feasible == (value >= bound)
    assert _candidate(value, high=bound).feasible == (value <= bound)


def test_a_minimum_that_always_holds_does_not_make_every_candidate_fail():
    assert _candidate(60_000.0, low=-100.0).feasible
    assert _candidate(60_000.0, low=0.0).feasible and not _candidate(-1.0, low=0.0).feasible
    assert _candidate(-5.0, high=10.0).feasible  # a negative output under a positive maximum


def test_no_constraints_means_every_evaluated_candidate_is_feasible():
    assert _candidate(60_000.0).feasible
    assert not _candidate(math.nan).feasible  # still needs its objective
    assert not _candidate(60_000.0, patterns=("spring.no_such_margin",)).feasible  # a name matching nothing


def test_constraints_empty_list_is_accepted_and_runs(cli, tmp_path):
    result = cli("optimize", _spec(tmp_path, constraints=[], method="slsqp"), "--out", tmp_path / "out", "--json")
    assert result.exit_code == 0, result.stdout + result.stderr
    assert "optimum" in result.stdout


@pytest.mark.parametrize("bound", [".nan", ".inf", "-.inf", "1" + "0" * 309])
def test_a_non_finite_or_huge_output_bound_is_bad_input(tmp_path, bound):
    path = tmp_path / "spec.yaml"
    text = yaml.safe_dump({"base": str(PAPER), "variables": {"spring.stiffness": {"low": "20 kN/m",
                                                                                   "high": "80 kN/m"}},
                           "objective": {"minimize": OUTPUT}, "steps": ["spring"], "verify": "none"})
    path.write_text(text + f"constraints:\n  - {{output: {OUTPUT}, min: {bound}}}\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"constraints\[0\]\.min = ") as caught:
        load_optimize_spec(path)
    assert "\n" not in str(caught.value)


def test_an_empty_verify_list_is_bad_input(tmp_path):
    with pytest.raises(ConfigError, match=r"verify = \[\]: names no step"):
        load_optimize_spec(_spec(tmp_path, verify=[]))


def test_min_margin_ratio_without_constraints_is_bad_input(tmp_path):
    with pytest.raises(ConfigError, match="constraints = \\[\\]"):
        load_optimize_spec(_spec(tmp_path, constraints=[], objective={"maximize": "min_margin_ratio"}))


def test_bounds_the_design_file_refuses_are_bad_input_before_the_search(cli, tmp_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("searched")

    monkeypatch.setattr("inpipe_design.optimize.runner.run_optimizer", refuse)
    spec = _spec(tmp_path, variables={"robot.mass": {"low": "50 kg", "high": "500 kg"}})
    result = cli("optimize", spec, "--out", tmp_path / "out")
    assert result.exit_code == 2, result.stdout + result.stderr
    assert result.stderr.strip().count("\n") == 0
    assert "variables.robot.mass.high = 500 kg: robot.mass does not allow it" in result.stderr
    assert "(0, 100] kg" in result.stderr
    choices = _spec(tmp_path, variables={}, choices={"robot.mass": ["2 kg", "200 kg"]})
    with pytest.raises(ConfigError, match=r"choices\.robot\.mass\[1\] = 200 kg: robot.mass does not allow it"):
        load_optimize_spec(choices)

