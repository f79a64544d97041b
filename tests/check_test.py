"""``inpipe check``: the CI gate over one or several design files, PASS/FAIL table, JUnit XML, exit codes.

Expected values: the paper's design passes (the paper built it); a 10 kN/m spring (a quarter of the
paper design's 42 kN/m) fails ``spring.stiffness``; a battery case of 40 mm cannot hold the 15 A h
pack that eq 18 asks for at 3 h (the paper's pack needs the 110 mm case), so ``battery.duration``
fails. The margins each file must report are the ones each step gives on its own (``run_until``).

The behaviours run on the contract design (tests/conftest.py: the bundled design with two 2-second scenarios and
no region map); one end-to-end test runs the bundled design itself (slow tier).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml
from design_support import steps_alone

from inpipe_design.pipeline import design as registry


@pytest.fixture
def cli(shared_cli, contract_design_run, contract_steps):
    """Every test runs on the session's shared step cache, with the contract design's chain already in it."""
    return shared_cli



def _expected_margins(path: Path, overrides: list[str] | None = None) -> list[str]:
    return [m.name for alone in steps_alone(path, tuple(overrides or ())).values() for m in alone.margins]


def _variant(tmp_path: Path, paper_path: Path, name: str, section: str, key: str, value: str) -> Path:
    """A copy of the paper design with one value changed (its provenance kept) and another name."""
    raw = yaml.safe_load(paper_path.read_text(encoding="utf-8"))
    raw["name"] = name
    raw[section][key] = {"value": value, "source": "test: deliberately out of spec"}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


def _cases(suite: ET.Element) -> dict[str, ET.Element]:
    return {case.get("name"): case for case in suite.findall("testcase")}


@pytest.mark.slow
def test_paper_design_passes_with_one_junit_case_per_margin(paper_design_run, cli, tmp_path, paper_path, monkeypatch):
    # paper_design_run first: the check reads the bundled design's chain from the shared step cache (a check stores
    # its steps without figures, which a later design run would have to compute again)
    monkeypatch.chdir(tmp_path)
    junit = tmp_path / "out" / "junit.xml"
    result = cli("check", paper_path, "--junit", junit)
    alone = [m for step in steps_alone(paper_path).values() for m in step.margins]
    expected = [m.name for m in alone]
    failing = [m.name for m in alone if not m.passed]
    assert result.exit_code == (1 if failing else 0), result.output
    for name in expected:
        assert name in result.stdout
    root = ET.parse(junit).getroot()
    assert root.tag == "testsuites"
    suites = root.findall("testsuite")
    assert len(suites) == 1
    cases = _cases(suites[0])
    assert list(cases) == expected
    assert [name for name, case in cases.items() if case.find("failure") is not None] == failing
    assert all(case.find("error") is None for case in cases.values())
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == \
        (str(len(expected)), str(len(failing)), "0")
    assert suites[0].get("name") == "paper-robot"
    assert not (tmp_path / "reports").exists()  # the gate writes no report


def test_weak_spring_fails_with_exit_1_and_a_junit_failure(cli, tmp_path, contract_design):
    weak = _variant(tmp_path, contract_design, "weak-spring", "spring", "stiffness", "10 kN/m")
    junit = tmp_path / "junit.xml"
    result = cli("check", contract_design, weak, "--junit", junit)
    assert result.exit_code == 1, result.output
    assert "weak-spring:spring.stiffness" in result.stderr
    root = ET.parse(junit).getroot()
    suites = {suite.get("name"): suite for suite in root.findall("testsuite")}
    assert set(suites) == {"contract-robot", "weak-spring"}
    weak_cases = _cases(suites["weak-spring"])
    printed = json.loads(cli("check", weak, "--json").stdout)["designs"][0]  # the same run, from the cache
    assert list(weak_cases) == [m["name"] for m in printed["margins"]]
    spring_names = [m.name for m in steps_alone(contract_design)["spring"].margins]
    assert [name for name in weak_cases if name.startswith("spring.")] == spring_names
    failure = weak_cases["spring.stiffness"].find("failure")
    assert failure is not None and failure.get("type") == "margin"
    assert "spring.stiffness: 10000 N/m < limit" in failure.get("message")
    assert weak_cases["spring.stiffness"].get("classname") == "weak-spring.spring"
    failures = [name for name, case in weak_cases.items() if case.find("failure") is not None]
    assert failures == printed["failed_margins"]
    assert suites["weak-spring"].get("failures") == str(len(failures))
    paper_failures = [m.name for step in steps_alone(contract_design).values() for m in step.margins if not m.passed]
    assert int(root.get("failures")) == len(failures) + len(paper_failures)


@pytest.mark.skipif("battery" not in registry.STEP_ORDER, reason="needs the battery step")
def test_too_small_battery_fails_battery_duration(cli, tmp_path, contract_design):
    result = cli("check", contract_design, "--set", "battery.case_length=40 mm", "--json")
    assert result.exit_code == 1, result.output
    document = json.loads(result.stdout)
    assert "contract-robot:battery.duration" in document["failed_margins"]
    margin = next(m for m in document["designs"][0]["margins"] if m["name"] == "battery.duration")
    limit_h = margin["limit"] if margin["unit"] == "h" else margin["limit"] / 3600.0
    assert limit_h == pytest.approx(3.0)  # the paper's 3 h target
    assert margin["value"] < margin["limit"]


def test_bad_file_exits_2_but_the_others_are_still_checked(cli, tmp_path, contract_design):
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: broken\npipe: [not, a, mapping]\n", encoding="utf-8")
    missing = tmp_path / "missing.yaml"
    junit = tmp_path / "junit.xml"
    result = cli("check", broken, contract_design, missing, "--junit", junit)
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    root = ET.parse(junit).getroot()
    suites = root.findall("testsuite")
    assert [s.get("name") for s in suites] == ["broken", "contract-robot", "missing"]
    for suite in (suites[0], suites[2]):
        error = suite.find("testcase/error")
        assert error is not None and error.get("type") == "bad input"
    assert len(_cases(suites[1])) == len(_expected_margins(contract_design))
    assert root.get("errors") == "2"


def test_json_document(cli, tmp_path, contract_design):
    result = cli("check", contract_design, "--set", "spring.stiffness=10 kN/m", "--json")
    assert result.exit_code == 1
    document = json.loads(result.stdout)
    assert document["passed"] is False and document["exit_code"] == 1
    (entry,) = document["designs"]
    assert entry["design"] == "contract-robot" and entry["error"] is None
    spring_names = [m.name for m in steps_alone(contract_design)["spring"].margins]
    assert [m["name"] for m in entry["margins"] if m["step"] == "spring"] == spring_names
    assert {m["step"] for m in entry["margins"]} <= {spec.name for spec in registry.all_steps()}
    assert "spring.stiffness" in entry["failed_margins"]
    assert "contract-robot:spring.stiffness" in document["failed_margins"]


def test_check_uses_the_step_cache(cli, tmp_path, contract_design):
    first = json.loads(cli("check", contract_design, "--json").stdout)
    second = json.loads(cli("check", contract_design, "--json").stdout)
    assert first["designs"][0]["margins"] == second["designs"][0]["margins"]
    assert all(second["designs"][0]["cache_hits"].values())


def test_junit_suites_of_two_files_with_one_design_name_stay_apart():
    from inpipe_design.verify.junit import SuiteResult, junit_xml
    from inpipe_design.verify.margins import Margin

    ok = Margin("spring.stiffness", 42e3, 40e3, "N/m", "min", True)
    weak = Margin("spring.stiffness", 10e3, 40e3, "N/m", "min", False)
    root = junit_xml([SuiteResult("paper-robot", "a.yaml", [ok]), SuiteResult("paper-robot", "b.yaml", [weak]),
                      SuiteResult("other", "c.yaml", [ok])]).getroot()
    names = [suite.get("name") for suite in root.findall("testsuite")]
    assert len(set(names)) == 3 and names[2] == "other"
    assert "a.yaml" in names[0] and "b.yaml" in names[1]
    classes = {case.get("classname") for case in root.iter("testcase")}
    assert len(classes) == 3
    assert (root.get("tests"), root.get("failures")) == ("3", "1")
    # 10 kN/m against 40 kN/m: ratio 0.25
    assert root.find("testsuite[2]/testcase/failure").get("message") == \
        "spring.stiffness: 10000 N/m < limit 40000 N/m (ratio 0.25)"
