"""Issue 13, sweep store: an edited, damaged or incomplete row is never trusted, and never a crash.

Cases 4 (edited row), 15 (invalid UTF-8), 16 (a row holding only a point_id), 17 (points.jsonl is a folder).
A bad row's point is evaluated again and counted; the results equal those of a fresh sweep.
"""

from __future__ import annotations

import json
import logging
import math
import textwrap

import pandas as pd
import pytest
from hardening_config_test import assert_bad_input, run_cli

import inpipe_design.sweep.evaluate as evaluate_module
from inpipe_design.errors import ConfigError
from inpipe_design.sweep.runner import run_sweep
from inpipe_design.sweep.spec import load_sweep_spec
from inpipe_design.sweep.store import STORE_NAME, PointStore, row_checksum

GRID = """
    name: store-check
    steps: [spring]
    grid:
      robot.traction_per_wheel: {values: ["6 N"]}
      robot.mass: {values: ["1.5 kg", "2.5 kg"]}
      pipe.friction_coefficient: {values: [0.6, 0.8]}
    plot_outputs: [spring.stiffness_required_N_per_m]
    """


class _Counter:
    """Stands in for evaluate_point and counts the points evaluated."""

    def __init__(self, real):
        self.real, self.calls = real, 0

    def __call__(self, context, point):
        self.calls += 1
        return self.real(context, point)


@pytest.fixture
def plan(tmp_path):
    path = tmp_path / "spec.yaml"
    path.write_text(textwrap.dedent(GRID), encoding="utf-8")
    return load_sweep_spec(path)


@pytest.fixture
def finished(tmp_path, plan, tmp_cache):
    """A finished 4-point sweep folder and its frame."""
    out = tmp_path / "out"
    outcome = run_sweep(plan, out)
    assert (outcome.points, outcome.evaluated, outcome.rejected) == (4, 4, 0)
    return out, outcome.frame


def _lines(out) -> list[str]:
    return (out / STORE_NAME).read_text(encoding="utf-8").splitlines()


def _rerun(plan, out, monkeypatch):
    counter = _Counter(evaluate_module.evaluate_point)
    monkeypatch.setattr(evaluate_module, "evaluate_point", counter)
    batch = evaluate_module.evaluate_batch

    def counted_batch(context, points):  # a chunk of several points goes through the batched steps (issue 14)
        counter.calls += len(points)
        return batch(context, points)

    monkeypatch.setattr(evaluate_module, "evaluate_batch", counted_batch)
    return run_sweep(plan, out), counter


# --- the checksum -------------------------------------------------------------------------------------------------

def test_every_stored_row_carries_a_checksum_of_its_content(finished):
    out, _ = finished
    for line in _lines(out):
        row = json.loads(line)
        assert row["checksum"] == row_checksum(row)
        assert {"point_id", "feasible", "passed", "error", "failed_margins"} <= set(row)


def test_the_checksum_changes_with_any_value_and_survives_a_json_round_trip():
    row = {"point_id": "p", "input.robot.mass_kg": 2.0, "output.x": {"float": "nan"}, "passed": True}
    again = json.loads(json.dumps(row))
    assert row_checksum(again) == row_checksum(row)
    assert row_checksum({**row, "input.robot.mass_kg": 2.0000000000000004}) != row_checksum(row)
    assert row_checksum({**row, "passed": False}) != row_checksum(row)
    assert row_checksum({**row, "checksum": "anything"}) == row_checksum(row)  # the checksum itself is left out


# --- case 4: an edited row ----------------------------------------------------------------------------------------

def test_4_an_edited_row_is_evaluated_again_and_counted(finished, plan, monkeypatch, caplog):
    out, fresh = finished
    lines = _lines(out)
    row = json.loads(lines[1])
    column = "output.spring.stiffness_required_N_per_m"
    row[column] = row[column] * 0.5  # a hand edit that keeps the old checksum
    lines[1] = json.dumps(row)
    (out / STORE_NAME).write_text("\n".join(lines) + "\n", encoding="utf-8")

    with caplog.at_level(logging.WARNING):
        outcome, counter = _rerun(plan, out, monkeypatch)
    assert counter.calls == 1 and (outcome.evaluated, outcome.reused, outcome.rejected) == (1, 3, 1)
    pd.testing.assert_frame_equal(outcome.frame, fresh)  # the edited value is not in the results
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "1 stored row(s) failed their checksum" in warnings[0]
    assert "1 of this sweep's points are evaluated again" in warnings[0]


@pytest.mark.slow
def test_4_the_cli_reports_the_rejected_rows(tmp_path, tmp_cache):
    spec = tmp_path / "spec.yaml"
    spec.write_text(textwrap.dedent(GRID), encoding="utf-8")
    out = tmp_path / "out"
    first = run_cli("sweep", spec, "--out", out, "--quiet", cwd=tmp_path, cache=tmp_cache)
    assert first.returncode in (0, 1), first.stderr
    lines = _lines(out)
    edited = [json.loads(line) for line in lines]
    edited[0]["passed"] = not edited[0]["passed"]
    edited[2]["input.robot.mass_kg"] = 9.0
    (out / STORE_NAME).write_text("\n".join(json.dumps(r) for r in edited) + "\n", encoding="utf-8")
    second = run_cli("sweep", spec, "--out", out, "--quiet", cwd=tmp_path, cache=tmp_cache)
    assert second.returncode == first.returncode, second.stderr
    assert "Traceback" not in second.stderr
    assert "2 stored row(s) failed their checksum" in second.stderr
    assert "4 points, 2 evaluated, 2 reused from the store" in second.stdout
    # Same verdicts and margins: everything after the summary line (and the design-file line before it).
    summary = next(i for i, line in enumerate(first.stdout.splitlines()) if line.startswith("Sweep "))
    assert first.stdout.splitlines()[summary + 1:] == second.stdout.splitlines()[summary + 1:]


# --- case 15: invalid UTF-8 ---------------------------------------------------------------------------------------

def test_15_invalid_utf8_bytes_do_not_stop_the_resume(finished, plan, monkeypatch):
    out, fresh = finished
    data = (out / STORE_NAME).read_bytes().split(b"\n")
    at = data[0].index(b'"opposing"') + 3
    data[0] = data[0][:at] + b"\xff\xfe" + data[0][at:]      # inside a text value: the row fails its checksum
    data[2] = b"\xc3\x28" + data[2]                           # before the row: the line is no JSON
    (out / STORE_NAME).write_bytes(b"\n".join(data))
    outcome, counter = _rerun(plan, out, monkeypatch)
    assert counter.calls == 2 and outcome.evaluated == 2 and outcome.reused == 2
    pd.testing.assert_frame_equal(outcome.frame, fresh)
    store = PointStore(out)
    assert len(store.load()) == 4  # the re-evaluated rows were appended; the damaged lines are ignored


# --- case 16: a row holding only a point_id -----------------------------------------------------------------------

def test_16_a_row_holding_only_its_point_id_is_not_a_result(finished, plan, monkeypatch):
    out, fresh = finished
    lines = _lines(out)
    point = json.loads(lines[3])["point_id"]
    lines[3] = json.dumps({"point_id": point})
    lines.append(json.dumps({"point_id": 17}))       # not even a valid id
    lines.append("[1, 2, 3]")                         # JSON, but no object
    (out / STORE_NAME).write_text("\n".join(lines) + "\n", encoding="utf-8")
    outcome, counter = _rerun(plan, out, monkeypatch)
    assert counter.calls == 1 and outcome.rejected == 1
    pd.testing.assert_frame_equal(outcome.frame, fresh)
    assert not outcome.frame["input.robot.mass_kg"].isna().any()


@pytest.mark.slow
def test_16_cli_figures_and_csv_are_complete(tmp_path, tmp_cache):
    spec = tmp_path / "spec.yaml"
    spec.write_text(textwrap.dedent(GRID), encoding="utf-8")
    out = tmp_path / "out"
    assert run_cli("sweep", spec, "--out", out, "--quiet", cwd=tmp_path, cache=tmp_cache).returncode in (0, 1)
    lines = _lines(out)
    lines[0] = json.dumps({"point_id": json.loads(lines[0])["point_id"]})
    (out / STORE_NAME).write_text("\n".join(lines) + "\n", encoding="utf-8")
    again = run_cli("sweep", spec, "--out", out, "--quiet", cwd=tmp_path, cache=tmp_cache)
    assert again.returncode in (0, 1) and "Traceback" not in again.stderr, again.stderr
    csv = pd.read_csv(out / "results.csv")
    assert len(csv) == 4 and not csv["input.robot.mass_kg"].isna().any()
    assert sorted(csv["input.robot.mass_kg"]) == [1.5, 1.5, 2.5, 2.5]


# --- case 17: points.jsonl is not a file --------------------------------------------------------------------------

def test_17_points_jsonl_replaced_by_a_folder(tmp_path, tmp_cache):
    spec = tmp_path / "spec.yaml"
    spec.write_text(textwrap.dedent(GRID), encoding="utf-8")
    out = tmp_path / "out"
    (out / STORE_NAME).mkdir(parents=True)
    proc = run_cli("sweep", spec, "--out", out, "--quiet", cwd=tmp_path, cache=tmp_cache)
    assert_bad_input(proc, STORE_NAME, "is a folder, not a sweep store")
    assert (out / STORE_NAME).is_dir() and list(out.iterdir()) == [out / STORE_NAME]  # nothing else touched


def test_17_a_link_or_a_file_in_the_way(tmp_path, plan):
    out = tmp_path / "out"
    out.mkdir()
    elsewhere = tmp_path / "elsewhere.jsonl"
    elsewhere.write_text("", encoding="utf-8")
    (out / STORE_NAME).symlink_to(elsewhere)
    with pytest.raises(ConfigError, match="is a link, not a sweep store"):
        run_sweep(plan, out)
    assert elsewhere.read_text(encoding="utf-8") == ""  # nothing written through the link
    blocked = tmp_path / "blocked"
    blocked.write_text("a file where the sweep folder should be", encoding="utf-8")
    with pytest.raises(ConfigError, match="cannot create the sweep folder"):
        run_sweep(plan, blocked)


def test_a_folder_in_the_way_of_results_csv(finished, plan):
    out, _ = finished
    (out / "results.csv").unlink()
    (out / "results.csv").mkdir()
    with pytest.raises(ConfigError, match="results.csv: cannot write the sweep results"):
        run_sweep(plan, out)


def test_nan_outputs_still_round_trip(tmp_path):
    store = PointStore(tmp_path)
    row = {"point_id": "p", "feasible": False, "passed": False, "failed_margins": "", "error": "x",
           "output.a": math.nan, "output.b": math.inf}
    with store:
        store.append([row])
    loaded = store.load()["p"]
    assert math.isnan(loaded["output.a"]) and loaded["output.b"] == math.inf and store.rejected == {}
