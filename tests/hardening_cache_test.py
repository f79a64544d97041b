"""Caches hold data, never code, and no cached number is used unchecked: step-cache entries (data-only
archives, signed Figure pickles), the units cache, the compiled model library."""

from __future__ import annotations

import hashlib
import math
import os
import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inpipe_design.config import load_config
from inpipe_design.pipeline import codec
from inpipe_design.pipeline.cache import CachedStep, StepCache
from inpipe_design.pipeline.run import run_design


class _Payload:
    """Unpickling this creates a folder: proof that the bytes ran."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (os.mkdir, (str(self.marker),))


def _with_checksum(body: bytes) -> bytes:
    return b"inpipe-step-cache 3 sha256=" + hashlib.sha256(body).hexdigest().encode() + b"\n" + body


def test_a_step_cache_entry_rewritten_as_a_pickle_with_a_matching_checksum_does_not_run(cli, tmp_cache, tmp_path):
    assert cli("spring", "--json").exit_code == 0
    entries = sorted((tmp_cache / "steps").glob("spring-*"))
    assert entries
    marker = tmp_path / "ran"
    body = pickle.dumps(_Payload(marker))
    for entry in entries:
        header = entry.read_bytes().partition(b"\n")[0]
        entry.write_bytes(header.split(b"sha256=")[0] + b"sha256=" + hashlib.sha256(body).hexdigest().encode()
                          + b"\n" + body)
    result = cli("spring", "--json")
    assert result.exit_code == 0, result.stderr
    assert not marker.exists()


def test_figure_pickles_are_used_only_with_this_users_signature(tmp_path):
    cache = StepCache(tmp_path / "steps")
    marker = tmp_path / "ran"
    entry = CachedStep("drag", {"x_m": 1.0}, [], [], {}, {"a.png": b"\x89PNG"}, None,
                       figures_vector={"a.png": pickle.dumps(_Payload(marker))})
    assert cache.put(entry, "k") is not None
    key = tmp_path / "steps" / ".signing-key"
    assert key.stat().st_mode & 0o777 == 0o600
    assert cache.get("drag", "k").figures_vector  # signed with this user's key: kept for the PDF
    key.write_bytes(b"\0" * 32)  # another key: the stored signature no longer verifies
    again = cache.get("drag", "k")
    assert again is not None and again.figures_vector == {} and again.figures_png == {"a.png": b"\x89PNG"}
    os.chmod(key, 0o644)  # a key others can read is no key
    assert StepCache(tmp_path / "steps")._signing_key(create=False) is None
    assert not marker.exists()


def test_the_payloads_come_back_from_the_cache_equal(tmp_path):
    config = load_config()
    cache = StepCache(tmp_path / "steps")
    first = run_design(config, cache=cache, steps=["battery"], draw_figures=False)
    again = run_design(config, cache=cache, steps=["battery"], draw_figures=False)
    assert all(record.cache_hit and record.payload_cached for record in again.records.values())
    for name, result in first.results.items():
        (tree, arrays), (tree_again, arrays_again) = codec.encode(result.payload), codec.encode(
            again.results[name].payload)
        assert tree_again == tree and len(arrays_again) == len(arrays), name
        assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(arrays, arrays_again, strict=True))
        assert again.results[name].margins == result.margins
        for table, frame in result.tables.items():
            assert again.results[name].tables[table].equals(frame)
    assert not list((tmp_path / "steps").glob("*.pkl"))


_leaves = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.text(max_size=5),
                    st.floats(allow_nan=True, allow_infinity=True), st.binary(max_size=8),
                    st.complex_numbers(allow_nan=False, max_magnitude=1e6),
                    st.lists(st.floats(allow_nan=True), max_size=4).map(np.array))
_trees = st.recursive(_leaves, lambda inner: st.one_of(
    st.lists(inner, max_size=3), st.lists(inner, max_size=3).map(tuple),
    st.dictionaries(st.one_of(st.text(max_size=4), st.integers(0, 9)), inner, max_size=3)), max_leaves=12)


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    if isinstance(a, dict):
        return isinstance(b, dict) and list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


@settings(max_examples=60, deadline=None)
@given(_trees)
def test_the_data_only_encoding_gives_back_what_it_was_given(value):
    assert _same(value, codec.loads(codec.dumps(value)))


def test_the_data_only_encoding_refuses_code_and_foreign_classes():
    for value in (len, lambda: 1, np.array([object()]), Path("x")):
        with pytest.raises(codec.Unencodable):
            codec.dumps(value)
    forged = {"$dc": "inpipe_design.cli.main:COMMANDS", "f": {}}  # only the library layers' dataclasses
    with pytest.raises(ValueError, match="not a module"):
        codec.decode(forged, {})
