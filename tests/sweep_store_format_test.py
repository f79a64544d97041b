"""The store's line format: one JSON encoding a row, and the rows of stores written by earlier versions still read."""

from __future__ import annotations

import hashlib
import json
import math

from inpipe_design.sweep.store import STORE_NAME, PointStore, row_checksum

ROW = {"point_index": 0, "point_id": "p0", "grid_index": 0, "sample": -1, "input.robot.mass_kg": 2.0,
       "output.spring.free_length_m": 0.1 + 0.2, "output.x_N": math.nan, "output.y": math.inf, "output.label": "é",
       "feasible": True, "passed": False, "failed_margins": "spring.min_rolling_margin", "error": ""}


def _lines(folder):
    return (folder / STORE_NAME).read_text(encoding="utf-8").splitlines(keepends=True)


def test_a_line_is_the_row_with_its_checksum_encoded_once(tmp_path):
    with PointStore(tmp_path) as store:
        store.append([ROW])
    (line,) = _lines(tmp_path)
    parsed = json.loads(line)
    assert list(parsed) == [*ROW, "checksum"]  # the row's column order, the checksum last
    assert line == json.dumps(parsed) + "\n"  # what encoding the row with its checksum gives
    assert parsed["checksum"] == row_checksum(parsed)
    assert parsed["output.x_N"] == {"float": "nan"} and parsed["output.y"] == {"float": "inf"}
    assert line.isascii()
    back = PointStore(tmp_path).load()["p0"]
    assert list(back) == list(ROW) and math.isnan(back["output.x_N"]) and back["output.y"] == math.inf
    assert {k: v for k, v in back.items() if k != "output.x_N"} == {k: v for k, v in ROW.items() if k != "output.x_N"}


def test_a_row_an_earlier_version_stored_is_still_trusted(tmp_path):
    # Earlier versions hashed the row's JSON with sorted keys (written out here, not taken from the store module).
    encoded = {**ROW, "output.x_N": {"float": "nan"}, "output.y": {"float": "inf"}}
    digest = hashlib.sha256(json.dumps(encoded, sort_keys=True).encode()).hexdigest()[:32]
    (tmp_path / STORE_NAME).write_text(json.dumps({**encoded, "checksum": digest}) + "\n", encoding="utf-8")
    store = PointStore(tmp_path)
    assert set(store.load()) == {"p0"} and not store.rejected
    edited = {**encoded, "input.robot.mass_kg": 2.5, "checksum": digest}
    (tmp_path / STORE_NAME).write_text(json.dumps(edited) + "\n", encoding="utf-8")
    store = PointStore(tmp_path)
    assert store.load() == {} and store.rejected == {"p0": "checksum mismatch"}
