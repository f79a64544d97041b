"""Disk cache of the generated model code, keyed by the model's source hash and the sympy version.

Location: ``$INPIPE_DYNAMICS_CACHE_DIR`` when set, else ``$INPIPE_CACHE_DIR/dynamics`` or the user's cache
directory (same root as the step cache).
An entry is a Python file whose first line names its key and whose last line is the sha256 of the rest;
an entry with another key, a wrong checksum, a syntax error or missing functions is rebuilt, never used, and an
entry in a folder (or a file) that is not the user's own or that others can write is never imported.
Writing goes through a temporary file and ``os.replace`` so a concurrent reader never sees half a file.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import importlib.util
import os
import sys
import tempfile
from pathlib import Path
from types import ModuleType

from inpipe_design.config.paths import dynamics_cache_folder, untrusted_reason

__all__ = ["MODEL_SOURCES", "model_key", "entry_path", "load_entry", "store_entry", "CacheMiss"]

_HERE = Path(__file__).resolve().parent
#: The files whose text defines the symbolic model and its code generation.
MODEL_SOURCES = ("parameters.py", "symbols.py", "kinematics.py", "calculus.py", "derivation.py", "codegen.py")
_CHECK_PREFIX = "# sha256: "


class CacheMiss(Exception):
    """No usable entry (absent, stale or corrupt); the reason is the message."""


def model_key() -> str:
    """sha256 of the model sources + the sympy and Python versions (16 hex digits).

    Returns
    -------
    str
        The cache key, 16 hexadecimal digits.
    """
    digest = hashlib.sha256()
    for name in MODEL_SOURCES:
        digest.update(name.encode())
        digest.update((_HERE / name).read_bytes())
    digest.update(importlib.metadata.version("sympy").encode())
    digest.update(f"{sys.version_info[:2]}".encode())
    return digest.hexdigest()[:16]


def entry_path(key: str, root: Path | None = None) -> Path:
    """Path of the cache entry for ``key``: ``model_<key>.py`` in the cache folder.

    Parameters
    ----------
    key : str
        Cache key (:func:`model_key`).
    root : pathlib.Path or None, optional
        Cache folder; default ``config.paths.dynamics_cache_folder()``.

    Returns
    -------
    pathlib.Path
        The entry's path (it may not exist).
    """
    base = Path(root) if root is not None else dynamics_cache_folder()
    return base / f"model_{key}.py"


def _checksum(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def store_entry(source: str, key: str, root: Path | None = None) -> Path | None:
    """Write ``source`` with its checksum line atomically; None if the cache folder is not writable.

    Parameters
    ----------
    source : str
        Generated Python source (:func:`~inpipe_design.dynamics.codegen.generate_source`).
    key : str
        Cache key.
    root : pathlib.Path or None, optional
        Cache folder; default ``config.paths.dynamics_cache_folder()``.

    Returns
    -------
    pathlib.Path or None
        The written entry, or None when the folder cannot be created or written.
    """
    path = entry_path(key, root)
    text = source if source.endswith("\n") else source + "\n"
    text += f"{_CHECK_PREFIX}{_checksum(text)}\n"
    try:
        if not path.parent.exists():
            path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".py", dir=path.parent)
    except OSError:
        return None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except OSError:  # e.g. disk full: leave no half-written temporary behind
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        return None
    return path


def load_entry(key: str, required: tuple[str, ...], root: Path | None = None) -> ModuleType:
    """Import the entry for ``key``; raise :class:`CacheMiss` unless it is complete and untouched.

    Parameters
    ----------
    key : str
        Cache key.
    required : tuple of str
        Names of the functions the entry must define.
    root : pathlib.Path or None, optional
        Cache folder; default ``config.paths.dynamics_cache_folder()``.

    Returns
    -------
    types.ModuleType
        The imported generated module.

    Raises
    ------
    CacheMiss
        When the entry is absent, its checksum or key does not match, it does not load, or it lacks a function.
    """
    path = entry_path(key, root)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CacheMiss(f"no entry ({type(exc).__name__})") from None
    body, _, last = text.rstrip("\n").rpartition("\n")
    if not last.startswith(_CHECK_PREFIX) or last[len(_CHECK_PREFIX):] != _checksum(body + "\n"):
        raise CacheMiss("checksum mismatch")
    if f"cache key {key}." not in body.split("\n", 1)[0]:
        raise CacheMiss("entry has another key")
    untrusted = untrusted_reason(path) or untrusted_reason(path.parent)
    if untrusted is not None:  # code another user could have written is never run (the checksum anyone can redo)
        raise CacheMiss(f"entry not trusted: {untrusted}")
    spec = importlib.util.spec_from_file_location(f"inpipe_dynamics_generated_{key}", path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # a corrupt entry must never be trusted
        raise CacheMiss(f"entry does not load ({type(exc).__name__})") from None
    missing = [name for name in required if not callable(getattr(module, name, None))]
    if missing or getattr(module, "KEY", None) != key:
        raise CacheMiss(f"entry lacks {', '.join(missing) or 'its key'}")
    return module
