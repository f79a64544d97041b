"""Sweep store: an edited, damaged or incomplete chunk or row is never trusted, and never a crash.

The store is a folder of Arrow chunks, each named by the sha256 of its bytes (inpipe_design/sweep/store.py); the
one-file JSON-lines store of earlier versions (``points.jsonl``, a checksum per row) is still read. A bad chunk's or
row's point is evaluated again and counted; the results equal those of a fresh sweep.
"""

from __future__ import annotations

import json
import logging
import math
import shutil
import textwrap

import pandas as pd
import pytest
from hardening_config_test import assert_bad_input, run_cli

import inpipe_design.sweep.evaluate as evaluate_module
from inpipe_design.errors import ConfigError
from inpipe_design.sweep.runner import run_sweep
from inpipe_design.sweep.spec import load_sweep_spec
from inpipe_design.sweep.store import LEGACY_STORE_NAME, STORE_NAME, PointStore, chunk_paths, row_checksum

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
    """A finished 4-point sweep folder (a chunk per point) and its frame."""
    out = tmp_path / "out"
    outcome = run_sweep(plan, out, chunk_size=1)
    assert (outcome.points, outcome.evaluated, outcome.rejected) == (4, 4, 0)
    assert len(chunk_paths(out)) == 4
    return out, outcome.frame


def _encode_legacy(value):
    return {"float": repr(value)} if isinstance(value, float) and not math.isfinite(value) else value


def _as_legacy_store(out) -> list[str]:
    """Turn the sweep folder's chunks into the JSON-lines store of earlier versions; return its lines."""
    rows = PointStore(out).load()
    lines = []
    for row in rows.values():
        encoded = {key: _encode_legacy(value) for key, value in row.items()}
        lines.append(json.dumps({**encoded, "checksum": row_checksum(encoded)}))
    shutil.rmtree(out / STORE_NAME)
    (out / LEGACY_STORE_NAME).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return lines


def _lines(out) -> list[str]:
    return (out / LEGACY_STORE_NAME).read_text(encoding="utf-8").splitlines()


def _rerun(plan, out, monkeypatch):
    counter = _Counter(evaluate_module.evaluate_point)
    monkeypatch.setattr(evaluate_module, "evaluate_point", counter)
    batch = evaluate_module.evaluate_batch

    def counted_batch(context, points):  # a chunk of several points goes through the batched steps
        counter.calls += len(points)
        return batch(context, points)

    monkeypatch.setattr(evaluate_module, "evaluate_batch", counted_batch)
    return run_sweep(plan, out), counter


# --- the checksum -------------------------------------------------------------------------------------------------

def test_every_chunk_is_named_by_the_checksum_of_its_bytes(finished):
    import hashlib

    out, _ = finished
    for path in chunk_paths(out):
        assert path.name.endswith(f"-{hashlib.sha256(path.read_bytes()).hexdigest()}.arrow")
    rows = PointStore(out).load()
    assert len(rows) == 4
    assert all({"point_id", "feasible", "passed", "error", "failed_margins"} <= set(row) for row in rows.values())


def test_an_edited_chunk_is_evaluated_again_and_counted(finished, plan, monkeypatch, caplog):
    import pyarrow as pa
    import pyarrow.ipc as ipc

    out, fresh = finished
    path = chunk_paths(out)[1]
    table = ipc.open_file(pa.py_buffer(path.read_bytes())).read_all()
    column = "output.spring.stiffness_required_N_per_m"
    edited = table.set_column(table.schema.get_field_index(column), column,
                              pa.array([table[column][0].as_py() * 0.5]))
    sink = pa.BufferOutputStream()
    with ipc.new_file(sink, edited.schema) as writer:
        writer.write_table(edited)
    path.write_bytes(sink.getvalue().to_pybytes())  # a hand edit that keeps the chunk's name
    with caplog.at_level(logging.WARNING):
        outcome, counter = _rerun(plan, out, monkeypatch)
    assert counter.calls == 1 and (outcome.evaluated, outcome.reused, outcome.rejected) == (1, 3, 1)
    pd.testing.assert_frame_equal(outcome.frame, fresh)  # the edited value is not in the results
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "1 stored row(s) or chunk(s) failed their checksum" in warnings[0]
    assert "1 of this sweep's points are evaluated again" in warnings[0]


def test_a_damaged_or_cut_chunk_is_evaluated_again(finished, plan, monkeypatch):
    out, fresh = finished
    first, second = chunk_paths(out)[:2]
    data = bytearray(first.read_bytes())
    data[len(data) // 2] ^= 0xFF  # a flipped byte
    first.write_bytes(bytes(data))
    second.write_bytes(second.read_bytes()[:40])  # cut short
    (out / STORE_NAME / "000009-not-a-checksum.arrow").write_bytes(b"ignored: not a chunk name")
    outcome, counter = _rerun(plan, out, monkeypatch)
    assert counter.calls == 2 and (outcome.evaluated, outcome.reused) == (2, 2)
    pd.testing.assert_frame_equal(outcome.frame, fresh)


def test_a_chunk_row_holding_only_its_point_id_is_not_a_result(finished, plan, monkeypatch):
    out, fresh = finished
    path = chunk_paths(out)[3]
    alone = path.parent.parent / "alone"
    (alone / STORE_NAME).mkdir(parents=True)
    shutil.copy(path, alone / STORE_NAME / path.name)
    (point_id,) = PointStore(alone).load()  # the point of that chunk
    path.unlink()
    with PointStore(out) as store:
        store.append([{"point_id": point_id}])  # a well-formed chunk, but no verdict columns
    outcome, counter = _rerun(plan, out, monkeypatch)
    assert outcome.rejected >= 1 and counter.calls == 1
    pd.testing.assert_frame_equal(outcome.frame, fresh)


# --- the JSON-lines store of earlier versions ---------------------------------------------------------------------

def test_an_earlier_versions_store_is_resumed(finished, plan, monkeypatch):
    out, fresh = finished
    _as_legacy_store(out)
    outcome, counter = _rerun(plan, out, monkeypatch)
    assert counter.calls == 0 and outcome.reused == 4
    pd.testing.assert_frame_equal(outcome.frame, fresh)
    for line in _lines(out):
        row = json.loads(line)
        assert row["checksum"] == row_checksum(row)


def test_the_checksum_changes_with_any_value_and_survives_a_json_round_trip():
    row = {"point_id": "p", "input.robot.mass_kg": 2.0, "output.x": {"float": "nan"}, "passed": True}
    again = json.loads(json.dumps(row))
    assert row_checksum(again) == row_checksum(row)
    assert row_checksum({**row, "input.robot.mass_kg": 2.0000000000000004}) != row_checksum(row)
    assert row_checksum({**row, "passed": False}) != row_checksum(row)
    assert row_checksum({**row, "checksum": "anything"}) == row_checksum(row)  # the checksum itself is left out


# --- an edited row ------------------------------------------------------------------------------------------------

def test_an_edited_row_of_an_earlier_versions_store_is_evaluated_again(finished, plan, monkeypatch, caplog):
    out, fresh = finished
    lines = _as_legacy_store(out)
    row = json.loads(lines[1])
    column = "output.spring.stiffness_required_N_per_m"
    row[column] = row[column] * 0.5  # a hand edit that keeps the old checksum
    lines[1] = json.dumps(row)
    (out / LEGACY_STORE_NAME).write_text("\n".join(lines) + "\n", encoding="utf-8")

    with caplog.at_level(logging.WARNING):
        outcome, counter = _rerun(plan, out, monkeypatch)
    assert counter.calls == 1 and (outcome.evaluated, outcome.reused, outcome.rejected) == (1, 3, 1)
    pd.testing.assert_frame_equal(outcome.frame, fresh)  # the edited value is not in the results
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "1 stored row(s) or chunk(s) failed their checksum" in warnings[0]
    assert "1 of this sweep's points are evaluated again" in warnings[0]


@pytest.mark.slow
def test_the_cli_reports_the_rejected_rows(tmp_path, tmp_cache):
    spec = tmp_path / "spec.yaml"
    spec.write_text(textwrap.dedent(GRID), encoding="utf-8")
    out = tmp_path / "out"
    first = run_cli("sweep", spec, "--out", out, "--quiet", "--chunk-size", "1", cwd=tmp_path, cache=tmp_cache)
    assert first.returncode in (0, 1), first.stderr
    for path in chunk_paths(out)[::2]:  # two edited chunks, their names kept
        data = bytearray(path.read_bytes())
        data[len(data) // 2] ^= 0x01
        path.write_bytes(bytes(data))
    second = run_cli("sweep", spec, "--out", out, "--quiet", cwd=tmp_path, cache=tmp_cache)
    assert second.returncode == first.returncode, second.stderr
    assert "Traceback" not in second.stderr
    assert "2 stored row(s) or chunk(s) failed their checksum" in second.stderr
    assert "4 points, 2 evaluated, 2 reused from the store" in second.stdout
    # Same verdicts and margins: everything after the summary line (and the design-file line before it).
    summary = next(i for i, line in enumerate(first.stdout.splitlines()) if line.startswith("Sweep "))
    assert first.stdout.splitlines()[summary + 1:] == second.stdout.splitlines()[summary + 1:]


# --- invalid UTF-8 -----------------------------------------------------------------------------------------------

def test_invalid_utf8_bytes_in_an_earlier_versions_store_do_not_stop_the_resume(finished, plan, monkeypatch):
    out, fresh = finished
    _as_legacy_store(out)
    data = (out / LEGACY_STORE_NAME).read_bytes().split(b"\n")
    at = data[0].index(b'"opposing"') + 3
    data[0] = data[0][:at] + b"\xff\xfe" + data[0][at:]      # inside a text value: the row fails its checksum
    data[2] = b"\xc3\x28" + data[2]                           # before the row: the line is no JSON
    (out / LEGACY_STORE_NAME).write_bytes(b"\n".join(data))
    outcome, counter = _rerun(plan, out, monkeypatch)
    assert counter.calls == 2 and outcome.evaluated == 2 and outcome.reused == 2
    pd.testing.assert_frame_equal(outcome.frame, fresh)
    store = PointStore(out)
    assert len(store.load()) == 4  # the re-evaluated rows went to chunks; the damaged lines are ignored


# --- a row holding only a point_id -------------------------------------------------------------------------------

def test_a_row_of_an_earlier_versions_store_holding_only_its_point_id_is_not_a_result(finished, plan, monkeypatch):
    out, fresh = finished
    lines = _as_legacy_store(out)
    point = json.loads(lines[3])["point_id"]
    lines[3] = json.dumps({"point_id": point})
    lines.append(json.dumps({"point_id": 17}))       # not even a valid id
    lines.append("[1, 2, 3]")                         # JSON, but no object
    (out / LEGACY_STORE_NAME).write_text("\n".join(lines) + "\n", encoding="utf-8")
    outcome, counter = _rerun(plan, out, monkeypatch)
    assert counter.calls == 1 and outcome.rejected == 1
    pd.testing.assert_frame_equal(outcome.frame, fresh)
    assert not outcome.frame["input.robot.mass_kg"].isna().any()


@pytest.mark.slow
def test_cli_figures_and_csv_are_complete_after_a_damaged_chunk(tmp_path, tmp_cache):
    spec = tmp_path / "spec.yaml"
    spec.write_text(textwrap.dedent(GRID), encoding="utf-8")
    out = tmp_path / "out"
    assert run_cli("sweep", spec, "--out", out, "--quiet", "--chunk-size", "1", cwd=tmp_path,
                   cache=tmp_cache).returncode in (0, 1)
    first = chunk_paths(out)[0]
    first.write_bytes(first.read_bytes()[:-8])
    again = run_cli("sweep", spec, "--out", out, "--quiet", "--csv", cwd=tmp_path, cache=tmp_cache)
    assert again.returncode in (0, 1) and "Traceback" not in again.stderr, again.stderr
    csv = pd.read_csv(out / "results.csv")
    assert len(csv) == 4 and not csv["input.robot.mass_kg"].isna().any()
    assert sorted(csv["input.robot.mass_kg"]) == [1.5, 1.5, 2.5, 2.5]


# --- the store's place taken by something else ---------------------------------------------------------------------

def test_the_store_folder_replaced_by_a_file_is_bad_input(tmp_path, tmp_cache):
    spec = tmp_path / "spec.yaml"
    spec.write_text(textwrap.dedent(GRID), encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    (out / STORE_NAME).write_text("mine", encoding="utf-8")
    proc = run_cli("sweep", spec, "--out", out, "--quiet", cwd=tmp_path, cache=tmp_cache)
    assert_bad_input(proc, STORE_NAME, "is a file, not a sweep store")
    assert (out / STORE_NAME).read_text(encoding="utf-8") == "mine" and list(out.iterdir()) == [out / STORE_NAME]


def test_a_link_or_a_file_in_the_way(tmp_path, plan):
    out = tmp_path / "out"
    out.mkdir()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (out / STORE_NAME).symlink_to(elsewhere)
    with pytest.raises(ConfigError, match="is a link, not a sweep store"):
        run_sweep(plan, out)
    assert list(elsewhere.iterdir()) == []  # nothing written through the link
    (out / STORE_NAME).unlink()
    (out / LEGACY_STORE_NAME).mkdir()
    with pytest.raises(ConfigError, match="points.jsonl: is a folder, not a sweep store"):
        run_sweep(plan, out)
    blocked = tmp_path / "blocked"
    blocked.write_text("a file where the sweep folder should be", encoding="utf-8")
    with pytest.raises(ConfigError, match="cannot create the sweep folder"):
        run_sweep(plan, blocked)


def test_a_folder_in_the_way_of_results_csv(finished, plan):
    out, _ = finished
    assert not (out / "results.csv").exists()  # only with --csv or the spec's outputs: [csv]
    (out / "results.csv").mkdir()
    with pytest.raises(ConfigError, match="results.csv: cannot write the sweep results"):
        run_sweep(plan, out, csv=True)


def test_nan_outputs_still_round_trip(tmp_path):
    store = PointStore(tmp_path)
    row = {"point_id": "p", "feasible": False, "passed": False, "failed_margins": "", "error": "x",
           "output.a": math.nan, "output.b": math.inf}
    with store:
        store.append([row])
    loaded = store.load()["p"]
    assert math.isnan(loaded["output.a"]) and loaded["output.b"] == math.inf and store.rejected == {}
