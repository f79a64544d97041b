"""On-disk cache of design-step results, keyed by the step's input hash and the toolkit's code.

An entry holds the step's summary, margins, calculation steps, tables, its payload and its figures as PNG bytes,
in a data-only format (``pipeline.codec``: JSON structure and numpy arrays in one ``.npz``, read with
``allow_pickle=False``): reading an entry never runs code, whatever its bytes. A payload that holds something
else (a function) is not stored; the step then runs again when a later step needs it.
The key is :func:`~inpipe_design.pipeline.design.step_cache_key` (the step's config values plus its
upstream keys) combined with a fingerprint of the package's source and data files, so an edited
step never reads a stale entry. Unreadable or mismatching entries are deleted and rebuilt.

Integrity: the first line of every entry holds the sha256 of the bytes that follow; an entry whose bytes
changed after it was written (one flipped bit, a truncation, an edit) fails the check and is rebuilt, never
used.

Vector figures: the PDF draws each figure again from its matplotlib Figure, which only a pickle holds. Those
pickles are signed (HMAC-SHA256) with a key of this user's (``.signing-key`` in the cache folder, mode 0600,
made on first use); a Figure is unpickled only when its signature verifies, and a key that is not the user's own
private file is not used (the PDF then shows the PNG). A checksum anyone can recompute; the signature only the
key's owner can make.

Location: ``$INPIPE_CACHE_DIR/steps`` or the platform's user cache directory
(``platformdirs.user_cache_dir("inpipe-design")/steps``).
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
import sys
import tempfile
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from inpipe_design.config.paths import cache_root
from inpipe_design.version import __version__

__all__ = ["CACHE_FORMAT", "CachedStep", "StepCache", "cache_root", "code_fingerprint", "encode_payload"]

CACHE_FORMAT = 3
#: First line of every entry: format, then the sha256 of the bytes that follow (a mismatch is a rebuild).
_HEADER = b"inpipe-step-cache 3 sha256="
_SUFFIX = ".npz"
_KEY_FILE = ".signing-key"
_PACKAGE_ROOT = Path(__file__).resolve().parents[1]


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """Hash of every source and data file of the package, the version and the Python version."""
    digest = hashlib.sha256(f"{__version__}|{sys.version_info[:2]}|{CACHE_FORMAT}".encode())
    for path in sorted(_PACKAGE_ROOT.rglob("*")):
        if path.is_file() and path.suffix in {".py", ".yaml", ".yml", ".json", ".csv", ".toml"} \
                and "__pycache__" not in path.parts:
            digest.update(str(path.relative_to(_PACKAGE_ROOT)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


@dataclass
class CachedStep:
    """What the cache keeps of one step's result."""

    name: str
    summary: dict[str, Any]
    margins: list
    steps: list
    tables: dict
    figures_png: dict[str, bytes] | None  # None: the run that stored it drew no figures
    payload_blob: bytes | None  # None: the payload could not be encoded (pipeline.codec)
    meta: dict[str, Any] = field(default_factory=dict)
    figures_vector: dict[str, bytes] = field(default_factory=dict)  # pickled Figures, signed on disk

    @property
    def has_payload(self) -> bool:
        return self.payload_blob is not None

    def payload(self) -> Any:
        from inpipe_design.pipeline import codec

        return codec.loads(self.payload_blob) if self.payload_blob is not None else None


def encode_payload(payload: Any) -> bytes | None:
    """The payload in the data-only format, or None when it holds something else (then the step re-runs when
    needed)."""
    from inpipe_design.pipeline import codec

    try:
        return codec.dumps(payload)
    except (codec.Unencodable, ValueError, OverflowError):
        return None


def _signature(key: bytes, figures: dict[str, bytes]) -> str:
    mac = hmac.new(key, digestmod=hashlib.sha256)
    for name in sorted(figures):
        data = figures[name]
        mac.update(f"{len(name)}:{name}:{len(data)}:".encode())
        mac.update(data)
    return mac.hexdigest()


def _private_file(path: Path) -> bool:
    """A regular file of this user's that no one else can read or write (what a signing key must be)."""
    try:
        info = os.lstat(path)
    except OSError:
        return False
    owner = os.getuid() if hasattr(os, "getuid") else info.st_uid
    return stat.S_ISREG(info.st_mode) and info.st_uid == owner and not info.st_mode & 0o077


class StepCache:
    """A folder of :class:`CachedStep` entries (data-only ``.npz`` archives), one file per (step, key)."""

    def __init__(self, root: Path | None = None):
        self.root = Path(root) if root is not None else cache_root() / "steps"

    def _path(self, name: str, key: str) -> Path:
        full = hashlib.sha256(f"{key}|{code_fingerprint()}".encode()).hexdigest()[:24]
        return self.root / f"{name}-{full}{_SUFFIX}"

    def _signing_key(self, create: bool) -> bytes | None:
        """This user's key for the Figure pickles; None when there is none (or it is not a private file)."""
        path = self.root / _KEY_FILE
        if not path.exists() and create:
            try:
                self.root.mkdir(parents=True, exist_ok=True)
                fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o600)
                with os.fdopen(fd, "wb") as out:
                    out.write(secrets.token_bytes(32))
            except OSError:  # a concurrent process made it first, or the folder is read-only
                pass
        if not _private_file(path):
            return None
        try:
            key = path.read_bytes()
        except OSError:
            return None
        return key if len(key) == 32 else None

    def get(self, name: str, key: str) -> CachedStep | None:
        """The entry for ``(name, key)``, or None; a corrupt entry is deleted."""
        from inpipe_design.pipeline import codec

        path = self._path(name, key)
        if not path.is_file():
            return None
        try:
            data = path.read_bytes()
            header, _, body = data.partition(b"\n")
            if not header.startswith(_HEADER) or header[len(_HEADER):].decode("ascii") != hashlib.sha256(
                    body).hexdigest():
                raise ValueError("checksum mismatch: the entry was changed after it was written")
            stored = codec.loads(body)
            if not isinstance(stored, dict) or stored.get("name") != name \
                    or not isinstance(stored.get("meta"), dict) or stored["meta"].get("key") != key:
                raise ValueError("entry does not match its key")
            blob = stored.get("payload")
            entry = CachedStep(name, dict(stored["summary"]), list(stored["margins"]), list(stored["steps"]),
                               dict(stored["tables"]), stored["figures_png"],
                               blob if isinstance(blob, bytes) else None, stored["meta"])
        except Exception:  # noqa: BLE001 - corrupt, truncated or from another version: rebuild
            path.unlink(missing_ok=True)
            return None
        vectors, signature = stored.get("figures_vector"), stored.get("figures_signature")
        if isinstance(vectors, dict) and vectors and isinstance(signature, str):
            signing_key = self._signing_key(create=False)
            if signing_key is not None and hmac.compare_digest(_signature(signing_key, vectors), signature):
                entry.figures_vector = vectors  # else: the PDF shows the PNGs
        return entry

    def put(self, entry: CachedStep, key: str) -> Path | None:
        """Store ``entry`` atomically (temp file + rename); None when the folder is not writable or the entry
        holds something the data-only format cannot (it is then not cached)."""
        from inpipe_design.pipeline import codec

        entry.meta["key"] = key
        path = self._path(entry.name, key)
        stored: dict[str, Any] = {"name": entry.name, "summary": entry.summary, "margins": list(entry.margins),
                                  "steps": list(entry.steps), "tables": dict(entry.tables),
                                  "figures_png": entry.figures_png, "payload": entry.payload_blob, "meta": entry.meta}
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            signing_key = self._signing_key(create=True) if entry.figures_vector else None
            if signing_key is not None:
                stored["figures_vector"] = dict(entry.figures_vector)
                stored["figures_signature"] = _signature(signing_key, entry.figures_vector)
            body = codec.dumps(stored)
            handle, temp = tempfile.mkstemp(prefix=f".{entry.name}-", dir=path.parent)
            with os.fdopen(handle, "wb") as out:
                out.write(_HEADER + hashlib.sha256(body).hexdigest().encode("ascii") + b"\n" + body)
            os.replace(temp, path)
        except (OSError, codec.Unencodable, ValueError, OverflowError):
            # A cache is an optimisation: an unwritable folder or an unencodable table only costs time.
            return None
        return path

    def clear(self) -> int:
        """Delete every entry (and those of the pickle format before it); return how many were removed."""
        removed = 0
        if self.root.is_dir():
            for pattern in (f"*{_SUFFIX}", "*.pkl"):
                for path in self.root.glob(pattern):
                    path.unlink(missing_ok=True)
                    removed += 1
        return removed
