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


needs_cc = pytest.mark.skipif(__import__("shutil").which("cc") is None and __import__("shutil").which("gcc") is None,
                              reason="no C compiler")


def _compiled(tmp_path, monkeypatch):
    from inpipe_design.dynamics import compiled
    from inpipe_design.dynamics.model import DynamicModel, load_model

    monkeypatch.setattr(compiled, "_LOADED", {})  # as a new process
    return DynamicModel(load_model()._m, root=tmp_path).compiled_kernels()


@pytest.mark.slow
@needs_cc
def test_a_library_rebuilt_from_edited_code_is_compiled_again_not_loaded(tmp_path, monkeypatch):
    first = _compiled(tmp_path, monkeypatch)
    assert first is not None
    record = first.path.with_name(first.path.name + ".sha256").read_text().strip()
    first.path.write_bytes(first.path.read_bytes() + b"\0edited")  # another library under the same name
    again = _compiled(tmp_path, monkeypatch)
    assert again is not None
    assert hashlib.sha256(again.path.read_bytes()).hexdigest() == record  # the compile's own output again


@pytest.mark.slow
@needs_cc
def test_a_truncated_library_is_compiled_again_not_a_crash(tmp_path, monkeypatch):
    import subprocess
    import sys

    library = _compiled(tmp_path, monkeypatch).path
    library.write_bytes(library.read_bytes()[: library.stat().st_size // 3])
    # in a child process: a truncated library mapped from disk would kill it with SIGBUS (exit 135)
    code = ("import sys; from pathlib import Path; from inpipe_design.dynamics.model import DynamicModel, load_model;"
            "k = DynamicModel(load_model()._m, root=Path(sys.argv[1])).compiled_kernels(); print(k.path)")
    again = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True,
                           env={**os.environ, "INPIPE_COMPILED": "1"}, timeout=120)
    assert again.returncode == 0, (again.returncode, again.stderr[-400:])
    assert Path(again.stdout.strip()) == library
    record = library.with_name(library.name + ".sha256").read_text().strip()
    assert hashlib.sha256(library.read_bytes()).hexdigest() == record


@needs_cc
def test_no_library_is_loaded_from_a_folder_others_can_write_or_a_file_of_another_user(tmp_path, monkeypatch):
    first = _compiled(tmp_path, monkeypatch)
    assert first is not None
    os.chmod(tmp_path, 0o777)
    assert _compiled(tmp_path, monkeypatch) is None  # the numpy code then
    os.chmod(tmp_path, 0o700)
    if os.getuid() == 0:
        os.chown(first.path, 4242, 4242)
        assert _compiled(tmp_path, monkeypatch) is None


def test_generated_model_code_others_could_have_written_is_not_imported(tmp_path):
    from inpipe_design.dynamics import cache as model_cache

    marker = tmp_path / "ran"
    source = f"# cache key k1.\nimport os\nos.mkdir({str(marker)!r})\nKEY = 'k1'\ndef f():\n    return 1\n"
    path = model_cache.store_entry(source, "k1", tmp_path / "dynamics")
    os.chmod(path, 0o666)
    with pytest.raises(model_cache.CacheMiss, match="writable by others"):
        model_cache.load_entry("k1", ("f",), tmp_path / "dynamics")
    os.chmod(path, 0o600)
    os.chmod(path.parent, 0o777)
    with pytest.raises(model_cache.CacheMiss, match="writable by others"):
        model_cache.load_entry("k1", ("f",), tmp_path / "dynamics")
    assert not marker.exists()
    os.chmod(path.parent, 0o700)
    assert model_cache.load_entry("k1", ("f",), tmp_path / "dynamics").f() == 1  # the user's own entry loads


def _fresh_units(monkeypatch, tmp_path):
    import inpipe_design.config.units as units

    monkeypatch.setenv("INPIPE_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(units, "_FACTS", {})
    monkeypatch.setattr(units, "_KIND_DIMENSIONS", {})
    monkeypatch.setattr(units, "_FACTS_LOADED", False)
    return units


def test_a_units_cache_with_a_changed_number_is_not_used(monkeypatch, tmp_path):
    import json

    units = _fresh_units(monkeypatch, tmp_path)
    assert units.parse_quantity("2.0 kg", "mass") == 2.0
    path = units._facts_path()
    header, _, body = path.read_bytes().partition(b"\n")
    data = json.loads(body)
    data["units"]["kg"]["scale"] = 1.5  # the scale of kg edited (or a flipped bit), the checksum line kept
    path.write_bytes(header + b"\n" + json.dumps(data).encode())
    units = _fresh_units(monkeypatch, tmp_path)
    assert units.parse_quantity("2.0 kg", "mass") == 2.0
    units = _fresh_units(monkeypatch, tmp_path)  # and the file was written again, whole
    assert units.parse_quantity("2.0 kg", "mass") == 2.0


def test_a_flipped_bit_in_the_units_cache_is_not_an_error(monkeypatch, tmp_path):
    units = _fresh_units(monkeypatch, tmp_path)
    expected = units.parse_quantity("103 mm", "length")
    path = units._facts_path()
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x04
    path.write_bytes(bytes(data))
    units = _fresh_units(monkeypatch, tmp_path)
    assert units.parse_quantity("103 mm", "length") == expected
    assert load_config().robot.mass > 0


def test_a_cached_step_keeps_its_vector_figures_for_the_pdf(tmp_path):
    from matplotlib.figure import Figure

    from inpipe_design.plots.output import figure_from_bytes

    config = load_config()
    cache = StepCache(tmp_path / "steps")
    first = run_design(config, cache=cache, steps=["drag"])
    again = run_design(config, cache=cache, steps=["drag"])
    assert again.records["drag"].cache_hit
    assert set(again.figures_vector["drag"]) == set(first.figures_vector["drag"]) != set()
    assert all(isinstance(figure_from_bytes(blob), Figure) for blob in again.figures_vector["drag"].values())
    assert again.figures_png["drag"] == first.figures_png["drag"]


def test_an_entry_cannot_name_a_class_reached_through_a_modules_imports():
    for name in ("inpipe_design.dynamics.compiled:subprocess.Popen", "inpipe_design.pipeline.codec:dataclasses.Field"):
        with pytest.raises(ValueError, match="library layers"):
            codec.decode({"$dc": name, "f": {}}, {})
