"""The store's chunk format (one Arrow IPC file a chunk, named by the sha256 of its bytes), and the JSON-lines
stores written by earlier versions still read."""

from __future__ import annotations

import hashlib
import json
import math

import pyarrow as pa
import pyarrow.ipc as ipc

from inpipe_design.sweep.store import LEGACY_STORE_NAME, PointStore, chunk_paths

ROW = {"point_index": 0, "point_id": "p0", "grid_index": 0, "sample": -1, "input.robot.mass_kg": 2.0,
       "output.spring.free_length_m": 0.1 + 0.2, "output.x_N": math.nan, "output.y": math.inf, "output.label": "é",
       "feasible": True, "passed": False, "failed_margins": "spring.min_rolling_margin", "error": ""}


def test_a_chunk_holds_the_rows_as_arrow_columns_under_its_checksum(tmp_path):
    other = {**ROW, "point_id": "p1", "point_index": 1, "output.label": 3}  # text at one point, a number at another
    with PointStore(tmp_path) as store:
        store.append([ROW, other])
    (path,) = chunk_paths(tmp_path)
    data = path.read_bytes()
    assert path.name == f"000001-{hashlib.sha256(data).hexdigest()}.arrow"
    table = ipc.open_file(pa.py_buffer(data)).read_all()
    assert table.column_names == list(ROW)  # the rows' column order
    assert table.schema.field("output.spring.free_length_m").type == pa.float64()  # binary floats, not text
    assert json.loads(table.schema.metadata[b"inpipe.json_columns"]) == ["output.label"]
    back = PointStore(tmp_path).load()
    assert list(back["p0"]) == list(ROW) and math.isnan(back["p0"]["output.x_N"]) and back["p0"]["output.y"] == math.inf
    assert {k: v for k, v in back["p0"].items() if k != "output.x_N"} == \
        {k: v for k, v in ROW.items() if k != "output.x_N"}
    assert back["p1"]["output.label"] == 3 and back["p1"]["output.spring.free_length_m"] == 0.1 + 0.2


def test_a_row_an_earlier_version_stored_is_still_trusted(tmp_path):
    # Earlier versions wrote one JSON line a row and hashed the row's JSON, first with sorted keys, later in the
    # row's column order (both written out here, not taken from the store module).
    encoded = {**ROW, "output.x_N": {"float": "nan"}, "output.y": {"float": "inf"}}
    for text in (json.dumps(encoded, sort_keys=True), json.dumps(encoded)):
        digest = hashlib.sha256(text.encode()).hexdigest()[:32]
        (tmp_path / LEGACY_STORE_NAME).write_text(json.dumps({**encoded, "checksum": digest}) + "\n",
                                                  encoding="utf-8")
        store = PointStore(tmp_path)
        loaded = store.load()
        assert set(loaded) == {"p0"} and not store.rejected and math.isnan(loaded["p0"]["output.x_N"])
        edited = {**encoded, "input.robot.mass_kg": 2.5, "checksum": digest}
        (tmp_path / LEGACY_STORE_NAME).write_text(json.dumps(edited) + "\n", encoding="utf-8")
        store = PointStore(tmp_path)
        assert store.load() == {} and store.rejected == {"p0": "checksum mismatch"}


def test_new_rows_of_a_resumed_earlier_store_go_to_chunks(tmp_path):
    encoded = {**ROW, "output.x_N": {"float": "nan"}, "output.y": {"float": "inf"}}
    digest = hashlib.sha256(json.dumps(encoded).encode()).hexdigest()[:32]
    (tmp_path / LEGACY_STORE_NAME).write_text(json.dumps({**encoded, "checksum": digest}) + "\n", encoding="utf-8")
    before = (tmp_path / LEGACY_STORE_NAME).read_bytes()
    store = PointStore(tmp_path)
    store.load()
    with store:
        store.append([{**ROW, "point_id": "p1", "point_index": 1}])
    assert (tmp_path / LEGACY_STORE_NAME).read_bytes() == before  # the earlier store is only read
    assert set(PointStore(tmp_path).load()) == {"p0", "p1"}
