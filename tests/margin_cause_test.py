"""Failing margins first, each with its root cause (issue 15).

Expected values: the spring that Shigley's Table 10-4 cannot make (music wire is covered up to 6.5 mm; a 200 kN/m
spring of index 12 needs more) fails its stress margins because no preferred wire meets the body and hook
stresses, as the issue words it; a 10 kN/m spring is below the 40.9 kN/m the paper's range needs (issue 6; 54.6 kN/m
with the bundled s0 = 115 mm of issue 18), so the top wheel slips. A margin that passes keeps exactly the JSON keys
it had before causes existed.

The bundled design fixes its wire (spring.design.wire_diameter = 6.5 mm, issue 18), so the no-wire cases run on a
copy of it without that key (:func:`_choosing_wire`): the sizing then chooses the wire, as it did before.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from inpipe_design.verify.margins import Margin, at_least, at_most

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
OLD_KEYS = {"name", "value", "limit", "unit", "kind", "passed", "source", "description", "ratio"}
NO_WIRE = ["spring.stiffness=200 kN/m", "spring.design.spring_index=12"]
NO_WIRE_CAUSE = "no preferred wire up to 6.5 mm meets the body and hook stresses"
WEAK_SPRING = "spring.stiffness=10 kN/m"


def test_cause_is_serialized_only_when_set():
    passing = at_least("x.a", 2.0, 1.0, "1", source="s", description="d", cause="would not matter")
    assert set(passing.to_dict()) == OLD_KEYS and passing.cause == ""  # a passing margin has no cause
    failing = at_most("x.b", 2.0, 1.0, "1", cause="too much of it")
    assert failing.to_dict()["cause"] == "too much of it"
    assert set(Margin("x.c", 0.0, 1.0, "1", "min", False).to_dict()) == OLD_KEYS


def _table_rows(stdout: str) -> list[str]:
    lines = stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("margin ") and "result" in line)
    rows = []
    for line in lines[start + 2:]:
        if not line.strip():
            break
        rows.append(line)
    return rows


def _verdicts(rows: list[str]) -> list[str]:
    return [row.split()[-1] for row in rows if not row.startswith("  cause: ")]


def _choosing_wire(folder: Path) -> Path:
    """configs/paper.yaml without its fixed wire diameter: the sizing takes the smallest preferred wire that passes."""
    lines = PAPER.read_text(encoding="utf-8").splitlines(keepends=True)
    kept = [line for line in lines if not line.lstrip().startswith("wire_diameter:")]
    assert len(kept) == len(lines) - 1
    path = folder / "choosing-wire.yaml"
    path.write_text("".join(kept), encoding="utf-8")
    return path


def test_spring_command_lists_failing_margins_first_with_the_wire_cause(cli, tmp_path):
    result = cli("spring", _choosing_wire(tmp_path), *[a for o in NO_WIRE for a in ("--set", o)])
    assert result.exit_code == 1, result.output
    rows = _table_rows(result.stdout)
    verdicts = _verdicts(rows)
    assert "FAIL" in verdicts and "PASS" in verdicts
    assert verdicts == sorted(verdicts)  # every FAIL before every PASS
    for name in ("spring.design.shear_stress", "spring.design.hook_bending_stress",
                 "spring.design.hook_torsion_stress"):
        index = next(i for i, row in enumerate(rows) if row.startswith(name + " "))
        assert rows[index].split()[-1] == "FAIL"
        assert rows[index + 1] == f"  cause: {NO_WIRE_CAUSE}"


def test_json_carries_the_cause_of_failing_margins_only(cli, tmp_path):
    result = cli("spring", _choosing_wire(tmp_path), "--json", *[a for o in NO_WIRE for a in ("--set", o)])
    margins = {m["name"]: m for m in json.loads(result.stdout)["margins"]}
    assert margins["spring.design.shear_stress"]["cause"] == NO_WIRE_CAUSE
    for margin in margins.values():
        if margin["passed"]:
            assert set(margin) == OLD_KEYS


def test_a_fixed_wire_that_fails_names_its_key(cli):
    # the bundled 6.5 mm wire (issue 18) under the same 200 kN/m spring: the cause is the fixed wire, not the table
    result = cli("spring", PAPER, "--json", *[a for o in NO_WIRE for a in ("--set", o)])
    margins = {m["name"]: m for m in json.loads(result.stdout)["margins"]}
    assert not margins["spring.design.shear_stress"]["passed"]
    assert "spring.design.wire_diameter = 6.5 mm" in margins["spring.design.shear_stress"]["cause"]


def test_failing_design_prints_the_failing_margins_first_with_causes(contract_whatif_run):
    """The session's what-if run of the contract design with a 10 kN/m spring."""
    assert contract_whatif_run.overrides == ("--set", WEAK_SPRING)
    result = contract_whatif_run.result
    assert result.exit_code == 1, result.output
    rows = _table_rows(result.stdout)
    verdicts = _verdicts(rows)
    failed = verdicts.count("FAIL")
    assert failed >= 2 and verdicts == ["FAIL"] * failed + ["PASS"] * (len(verdicts) - failed)
    index = next(i for i, row in enumerate(rows) if row.startswith("spring.rolling_margin "))
    assert rows[index + 1].startswith("  cause: the spring is too soft: spring.stiffness = 10000 N/m")
    document = contract_whatif_run.document
    rolling = next(m for m in document["margins"] if m["name"] == "spring.rolling_margin")
    # K_required of the paper design with this spring (the rolling resistance of its press couples in, docs/spring.md)
    assert re.search(r"K_required = \d{5} N/m", rolling["cause"]), rolling["cause"]
    assert all(set(m) == OLD_KEYS | {"step"} for m in document["margins"] if m["passed"])


def test_failing_check_prints_the_failing_margins_first(shared_cli, contract_design, contract_whatif_run, tmp_path):
    result = shared_cli("check", contract_design, "--set", WEAK_SPRING,
                        "--junit", tmp_path / "junit.xml")
    assert result.exit_code == 1, result.output
    verdicts = _verdicts(_table_rows(result.stdout))
    failed = verdicts.count("FAIL")
    assert failed >= 2 and verdicts[:failed] == ["FAIL"] * failed and "FAIL" not in verdicts[failed:]
    assert "cause: the spring is too soft" in (tmp_path / "junit.xml").read_text()


def test_a_run_that_left_the_model_names_it_as_the_cause():
    from inpipe_design.config import load_config
    from inpipe_design.sim.metrics import RunMetrics
    from inpipe_design.verify.simulate import scenario_margins

    nan, inf = math.nan, math.inf
    metrics = RunMetrics(nan, nan, nan, nan, nan, nan, inf, inf, inf, 0.0, 10.5, 3.0, inf, 0.09, -8.0,
                         left_model_at_s=0.1)
    margins = scenario_margins("exp-2", metrics, load_config(PAPER).criteria)
    assert margins and all(not m.passed for m in margins)
    assert all("left the model at t = 0.1 s" in m.cause for m in margins)
