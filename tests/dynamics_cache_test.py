"""The generated-code cache: reused when intact, rebuilt when corrupt or stale, never trusted blindly."""

from __future__ import annotations

import pytest

from inpipe_design.dynamics import cache
from inpipe_design.dynamics import model as model_module
from inpipe_design.dynamics.model import load_model


@pytest.mark.slow  # two fresh derivations
def test_cache_reuse_corruption_and_stale_entries(tmp_path):
    model_module._LOADED.clear()
    first = load_model(root=tmp_path)
    assert first.source == "derived"
    path = cache.entry_path(first.key, tmp_path)
    assert path.is_file()
    model_module._LOADED.clear()
    assert load_model(root=tmp_path).source == "cache"

    # A tampered body fails its checksum and is rebuilt.
    text = path.read_text()
    path.write_text(text.replace("return (", "return (1.0 + ", 1))
    model_module._LOADED.clear()
    rebuilt = load_model(root=tmp_path)
    assert rebuilt.source == "derived"
    assert path.read_text() == text

    # A truncated file and an entry written under another key are misses too.
    path.write_text(text[: len(text) // 2])
    try:
        cache.load_entry(first.key, ("wall_scalar",), tmp_path)
        raise AssertionError("truncated entry accepted")
    except cache.CacheMiss:
        pass
    other = cache.entry_path("0" * 16, tmp_path)
    other.write_text(text)
    try:
        cache.load_entry("0" * 16, ("wall_scalar",), tmp_path)
        raise AssertionError("entry with another key accepted")
    except cache.CacheMiss:
        pass
    model_module._LOADED.clear()


def test_key_changes_with_the_model_source(monkeypatch):
    key = cache.model_key()
    monkeypatch.setattr(cache, "MODEL_SOURCES", cache.MODEL_SOURCES[:-1])
    assert cache.model_key() != key
