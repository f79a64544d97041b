"""The sweep's result store: one JSON line per finished point, appended as points finish.

An interrupted sweep keeps every point it finished (each batch of lines is flushed to the OS when
written, and synced to disk at most once a second and on close; a half-written last line is ignored
on reading). A rerun reads the store and skips the points whose
hash is already there. When the sweep ends the rows become ``results.parquet`` and ``results.csv``.

Each row carries a ``checksum`` of everything else in it (inputs, outputs, margins, verdict): a row edited by
hand or damaged on disk fails it and is not trusted, and neither is a row missing the verdict columns; such
points are evaluated again and counted in :attr:`PointStore.rejected`. (The checksum detects edits and damage;
it is no signature: whoever edits a row can recompute it.) Bytes that are not UTF-8 and lines that are not
JSON objects are skipped (:attr:`PointStore.unreadable`), never a crash.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd

from inpipe_design.errors import ConfigError
from inpipe_design.verify.margins import MARGIN_COLUMN_PREFIX

__all__ = ["STORE_NAME", "PointStore", "rows_to_frame", "write_results", "row_checksum"]

STORE_NAME = "points.jsonl"
_SYNC_INTERVAL_S = 1.0


def _encode(value: Any) -> Any:
    # JSON has no NaN/inf; encode them so a float column round-trips exactly (repr of finite floats is exact).
    if isinstance(value, float) and not math.isfinite(value):
        return {"float": repr(value)}
    return value


def _encoded_row(row: dict[str, Any]) -> dict[str, Any]:
    """The row's values as stored (:func:`_encode` of each), without a ``checksum`` it may carry."""
    encoded = dict(row)
    encoded.pop(_CHECKSUM, None)
    # One sum finds a NaN or an infinity among the floats (it propagates both); only then look value by value. A
    # finite sum overflowing to inf only sends the row through the exact check below.
    if not math.isfinite(sum([v for v in encoded.values() if isinstance(v, float)])):
        for key, value in encoded.items():
            if isinstance(value, float) and not math.isfinite(value):
                encoded[key] = _encode(value)
    return encoded


def _decode(value: Any) -> Any:
    if isinstance(value, dict) and set(value) == {"float"}:
        return float(value["float"])
    return value


#: Columns every stored row must have, with their types (evaluate.evaluate_point writes them all).
_REQUIRED = {"point_id": str, "feasible": bool, "passed": bool, "failed_margins": str, "error": str}
_CHECKSUM = "checksum"


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def row_checksum(encoded: dict[str, Any]) -> str:
    """Checksum of a row as stored (JSON-encoded values, without its ``checksum``): sha256 of its JSON text.

    The text keeps the row's column order, so the line written is that text with the checksum appended: one
    JSON encoding a row (a row is about 300 values). Reading a line back gives the same order, hence the same text.
    """
    return _digest(json.dumps({k: v for k, v in encoded.items() if k != _CHECKSUM}))


def _sorted_checksum(encoded: dict[str, Any]) -> str:
    """The checksum of stores written by earlier versions (still read): of the row's JSON with sorted keys."""
    return _digest(json.dumps({k: v for k, v in encoded.items() if k != _CHECKSUM}, sort_keys=True))


def _row_problem(encoded: Any) -> str | None:
    """Why a parsed line is not a trustworthy row, or None."""
    if not isinstance(encoded, dict):
        return "not a JSON object"
    stored = encoded.get(_CHECKSUM)
    if stored != row_checksum(encoded) and stored != _sorted_checksum(encoded):
        return "checksum mismatch" if _CHECKSUM in encoded else "no checksum"
    for column, kind in _REQUIRED.items():
        if not isinstance(encoded.get(column), kind):
            return f"no valid '{column}'"
    return None


class PointStore:
    """Append-only JSONL store of finished rows, keyed by ``point_id``."""

    def __init__(self, folder: Path):
        self.path = Path(folder) / STORE_NAME
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:  # a file where the folder should be, no permission, ...
            raise ConfigError(f"{self.path.parent}: cannot create the sweep folder ({exc.strerror or exc})") from None
        try:
            mode = self.path.lstat().st_mode
        except FileNotFoundError:
            mode = None
        except OSError as exc:
            raise ConfigError(f"{self.path}: cannot read the sweep store ({exc.strerror or exc})") from None
        if mode is not None and not stat.S_ISREG(mode):
            kind = "a folder" if stat.S_ISDIR(mode) else "a link" if stat.S_ISLNK(mode) else "not a regular file"
            raise ConfigError(f"{self.path}: is {kind}, not a sweep store (a plain file); move it away or give "
                              f"another --out folder")
        self._file = None
        self._synced_at = 0.0
        #: Point ids whose stored rows all failed their check (edited, damaged, incomplete), with the reason.
        self.rejected: dict[str, str] = {}
        #: Complete lines that could not be read at all (not UTF-8, not JSON, no point id).
        self.unreadable = 0

    def load(self) -> dict[str, dict[str, Any]]:
        """Rows already finished that pass their checks, by point id (the last valid row of an id wins)."""
        rows: dict[str, dict[str, Any]] = {}
        self.rejected, self.unreadable = {}, 0
        if not self.path.is_file():
            return rows
        try:
            with self.path.open("rb") as handle:
                for raw in handle:
                    self._read_line(raw, rows)
        except OSError as exc:
            raise ConfigError(f"{self.path}: cannot read the sweep store ({exc.strerror or exc})") from None
        return rows

    def _read_line(self, raw: bytes, rows: dict[str, dict[str, Any]]) -> None:
        if not raw.strip():
            return
        try:
            # Bytes that are not UTF-8 become U+FFFD: the row then fails its checksum (rows are written as ASCII).
            encoded = json.loads(raw.decode("utf-8", errors="replace"))
        except (ValueError, RecursionError):
            if raw.endswith(b"\n"):  # a last line without its newline is a write cut short: expected, not counted
                self.unreadable += 1
            return
        problem = _row_problem(encoded)
        point = encoded.get("point_id") if isinstance(encoded, dict) else None
        if problem is None:
            try:
                rows[point] = {k: _decode(v) for k, v in encoded.items() if k != _CHECKSUM}
            except (TypeError, ValueError):  # a float code that is not a float: not a row this code wrote
                problem = "unreadable value"
            else:
                self.rejected.pop(point, None)
                return
        if isinstance(point, str) and point not in rows:
            self.rejected[point] = problem
        elif not isinstance(point, str):
            self.unreadable += 1

    def __enter__(self) -> PointStore:
        try:
            needs_newline = self.path.is_file() and self.path.stat().st_size > 0 and not self._ends_with_newline()
            self._file = self.path.open("a", encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"{self.path}: cannot write the sweep store ({exc.strerror or exc})") from None
        if needs_newline:
            self._file.write("\n")
        return self

    def _ends_with_newline(self) -> bool:
        with self.path.open("rb") as handle:
            handle.seek(-1, os.SEEK_END)
            return handle.read(1) == b"\n"

    def append(self, rows: Iterable[dict[str, Any]]) -> None:
        lines = []
        for row in rows:
            encoded = _encoded_row(row)
            text = json.dumps(encoded)  # = the text row_checksum(encoded) hashes
            # = json.dumps({**encoded, "checksum": ...}): the same line as encoding the row with its checksum
            lines.append(f'{text[:-1]}, "{_CHECKSUM}": "{_digest(text)}"}}\n' if encoded else
                         f'{{"{_CHECKSUM}": "{_digest(text)}"}}\n')
        self._file.write("".join(lines))
        self._file.flush()  # an interrupted or killed process keeps what is flushed
        now = time.monotonic()
        if now - self._synced_at > _SYNC_INTERVAL_S:  # fsync costs milliseconds: not after every point
            os.fsync(self._file.fileno())
            self._synced_at = now

    def __exit__(self, *exc) -> None:
        if self._file is not None:
            self._file.flush()
            os.fsync(self._file.fileno())
            self._file.close()
            self._file = None


_FRONT = ["point_index", "point_id", "grid_index", "sample"]
_BACK = ["feasible", "passed", "failed_margins", "error"]


def rows_to_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """Rows -> DataFrame in point order: identity, inputs, outputs, margins, then the verdict columns.

    A column missing in some rows (outputs of an infeasible point) is NaN / <NA>; bool columns with
    gaps use pandas' nullable ``boolean`` dtype so Parquet keeps them as booleans.
    """
    frame = pd.DataFrame.from_records(rows)
    if frame.empty:
        return pd.DataFrame(columns=_FRONT + _BACK)
    frame = frame.sort_values("point_index", kind="stable").reset_index(drop=True)
    middle = [c for c in frame.columns if c not in _FRONT and c not in _BACK]
    inputs = [c for c in middle if c.startswith("input.")]
    outputs = [c for c in middle if c.startswith("output.")]
    margins = [c for c in middle if c.startswith(MARGIN_COLUMN_PREFIX)]
    others = [c for c in middle if c not in inputs + outputs + margins]
    frame = frame[_FRONT + inputs + outputs + margins + others + _BACK]
    for column in frame.columns:
        if frame[column].dtype != object:
            continue
        values = frame[column].dropna()
        kinds = {type(v) for v in values}
        if kinds == {bool}:
            frame[column] = frame[column].astype("boolean")
        elif len(kinds) > 1 and kinds <= {int, float}:
            frame[column] = frame[column].astype(float)
        elif len(kinds) > 1:
            # A summary value that is text at some points and a number at others: Parquet needs one type.
            frame[column] = frame[column].map(lambda v: v if v is None or (isinstance(v, float) and math.isnan(v))
                                              else str(v))
    return frame


def write_results(frame: pd.DataFrame, folder: Path) -> list[Path]:
    """``results.parquet`` and ``results.csv`` in ``folder``, each written to a temp name then renamed."""
    folder = Path(folder)
    written = []
    for name, writer in (("results.parquet", lambda p: frame.to_parquet(p, index=False)),
                         ("results.csv", lambda p: frame.to_csv(p, index=False))):
        target = folder / name
        temporary = folder / f".{name}.tmp"
        try:
            writer(temporary)
            os.replace(temporary, target)
        except OSError as exc:  # e.g. a folder in the way of results.csv: the user's folder, not a bug
            raise ConfigError(f"{target}: cannot write the sweep results ({exc.strerror or exc})") from None
        written.append(target)
    return written
