"""The sweep's result store: Arrow IPC chunks of finished points, each named by its checksum.

Every batch of finished rows becomes one file ``points/<sequence>-<sha256 of its bytes>.arrow`` (Arrow IPC, one
record batch, columnar and binary: floats are stored as they are, not turned into text). It is written to a
temporary name in the same folder, then renamed, so an interrupted or killed sweep keeps every chunk it finished
and never leaves half a chunk under a chunk's name. A rerun reads the chunks and skips the points already there.
When the sweep ends the rows become ``results.parquet`` (and ``results.csv`` when asked for).

A chunk whose bytes no longer match the checksum in its name (edited or damaged) is not trusted: its points are
evaluated again and counted in :attr:`PointStore.rejected` (or, when it cannot be read at all, in
:attr:`PointStore.unreadable`); so is a row missing the verdict columns. (The checksum detects edits and damage;
it is no signature: whoever edits a chunk can rename it.)

Stores written by earlier versions, one JSON line a row in ``points.jsonl``, each row with a ``checksum`` of its
other values, are still read (their rows are checked the same way) and resumed: new rows go to chunks beside it.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import stat
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd

from inpipe_design.errors import ConfigError
from inpipe_design.verify.margins import MARGIN_COLUMN_PREFIX

__all__ = ["STORE_NAME", "LEGACY_STORE_NAME", "SWEEP_MARKER", "PointStore", "rows_to_frame", "write_results",
           "row_checksum", "chunk_paths"]

#: The store: a folder of Arrow chunks in the sweep's folder.
STORE_NAME = "points"
#: The one-file JSON-lines store of earlier versions (read, never written).
LEGACY_STORE_NAME = "points.jsonl"
#: The file that marks a folder as a sweep's: a folder of other files is never written into.
SWEEP_MARKER = ".inpipe-sweep"
_CHUNK = re.compile(r"(\d{6,})-([0-9a-f]{64})\.arrow")
#: Schema metadata naming the columns stored as JSON text (values of more than one type, e.g. text and numbers).
_JSON_COLUMNS = b"inpipe.json_columns"

#: Columns every stored row must have, with their types (evaluate.evaluate_point writes them all).
_REQUIRED = {"point_id": str, "feasible": bool, "passed": bool, "failed_margins": str, "error": str}
_CHECKSUM = "checksum"


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _decode(value: Any) -> Any:
    if isinstance(value, dict) and set(value) == {"float"}:
        return float(value["float"])
    return value


def row_checksum(encoded: dict[str, Any]) -> str:
    """Checksum of a row of the earlier JSON-lines store (JSON-encoded values, without its ``checksum``): sha256 of
    its JSON text, in the row's column order."""
    return _digest(json.dumps({k: v for k, v in encoded.items() if k != _CHECKSUM}))


def _sorted_checksum(encoded: dict[str, Any]) -> str:
    """The checksum of the oldest JSON-lines stores: of the row's JSON with sorted keys."""
    return _digest(json.dumps({k: v for k, v in encoded.items() if k != _CHECKSUM}, sort_keys=True))


def _row_problem(row: Any) -> str | None:
    """Why a row is not a trustworthy result, or None (the verdict columns and their types)."""
    if not isinstance(row, dict):
        return "not a row"
    for column, kind in _REQUIRED.items():
        if not isinstance(row.get(column), kind):
            return f"no valid '{column}'"
    return None


def _legacy_problem(encoded: Any) -> str | None:
    if not isinstance(encoded, dict):
        return "not a JSON object"
    stored = encoded.get(_CHECKSUM)
    if stored != row_checksum(encoded) and stored != _sorted_checksum(encoded):
        return "checksum mismatch" if _CHECKSUM in encoded else "no checksum"
    return _row_problem(encoded)


#: Python types a column may hold natively (all its values of one of them, or None).
_NATIVE = (bool, int, float, str)


def _table(rows: list[dict[str, Any]]):
    """The rows as one Arrow table, a column per key of any row (in the order the keys first appear; a row without
    a key has a null there). A column of one type (bool, int, float or text) is stored natively; any other column
    (values of several types, lists, mappings) as JSON text, so that every value comes back as it went in."""
    import pyarrow as pa

    keys = list(dict.fromkeys(key for row in rows for key in row))
    arrays, as_json = {}, []
    for key in keys:
        values = [row.get(key) for row in rows]
        kinds = {type(v) for v in values if v is not None}
        array = None
        if len(kinds) <= 1 and kinds <= set(_NATIVE):
            try:
                array = pa.array(values, pa.string() if not kinds else None)
            except (pa.ArrowException, OverflowError):  # e.g. an integer beyond 64 bits
                array = None
        if array is None:
            array = pa.array([None if v is None else json.dumps(v) for v in values], pa.string())
            as_json.append(key)
        arrays[key] = array
    table = pa.table(arrays) if arrays else pa.table({})
    return table.replace_schema_metadata({_JSON_COLUMNS: json.dumps(as_json).encode()})


def _rows(table) -> list[dict[str, Any]]:
    """The rows of a chunk's table (:func:`_table`'s inverse; a key another row of the chunk has but this one had
    not comes back as None, as a missing value of the results frame)."""
    metadata = table.schema.metadata or {}
    as_json = set(json.loads(metadata.get(_JSON_COLUMNS, b"[]")))
    rows = table.to_pylist()
    if as_json:
        for row in rows:
            for key in as_json:
                if row.get(key) is not None:
                    row[key] = json.loads(row[key])
    return rows


def chunk_paths(folder: Path) -> list[Path]:
    """The chunk files of the store in ``folder`` (the sweep's folder), in the order they were written."""
    store = Path(folder) / STORE_NAME
    try:
        names = [entry.name for entry in os.scandir(store) if _CHUNK.fullmatch(entry.name)]
    except FileNotFoundError:
        return []
    except OSError as exc:
        raise ConfigError(f"{store}: cannot read the sweep store ({exc.strerror or exc})") from None
    return [store / name for name in sorted(names, key=lambda n: (int(n.split("-", 1)[0]), n))]


def _kind(mode: int) -> str:
    return "a folder" if stat.S_ISDIR(mode) else "a link" if stat.S_ISLNK(mode) else "a file" \
        if stat.S_ISREG(mode) else "a special file"


class PointStore:
    """Append-only store of finished rows in Arrow chunks, keyed by ``point_id`` (module docstring)."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.path = self.folder / STORE_NAME
        self.legacy_path = self.folder / LEGACY_STORE_NAME
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:  # a file where the folder should be, no permission, ...
            raise ConfigError(f"{self.folder}: cannot create the sweep folder ({exc.strerror or exc})") from None
        for path, wanted in ((self.path, stat.S_ISDIR), (self.legacy_path, stat.S_ISREG)):
            try:
                mode = path.lstat().st_mode
            except FileNotFoundError:
                continue
            except OSError as exc:
                raise ConfigError(f"{path}: cannot read the sweep store ({exc.strerror or exc})") from None
            if not wanted(mode):
                expected = "a folder of chunks" if wanted is stat.S_ISDIR else "a plain file"
                raise ConfigError(f"{path}: is {_kind(mode)}, not a sweep store ({expected}); move it away or give "
                                  f"another --out folder")
        self._claim_folder()
        self._sequence = 0
        self._written: list[Path] = []
        self._open = False
        #: Point ids whose stored rows all failed their check (edited, damaged, incomplete), with the reason.
        self.rejected: dict[str, str] = {}
        #: Stored pieces that could not be read at all (a damaged chunk, a legacy line that is not JSON).
        self.unreadable = 0

    def _claim_folder(self) -> None:
        """Mark the folder as a sweep's; refuse one that holds files of someone else (nothing of theirs is
        overwritten: results.parquet, results.csv and the figures would be)."""
        marker = self.folder / SWEEP_MARKER
        if marker.is_file():
            return
        try:
            entries = [entry.name for entry in os.scandir(self.folder)]
        except OSError as exc:
            raise ConfigError(f"{self.folder}: cannot read the sweep folder ({exc.strerror or exc})") from None
        ours = STORE_NAME in entries or LEGACY_STORE_NAME in entries  # a sweep's folder, of this or earlier versions
        if entries and not ours:
            raise ConfigError(f"--out {self.folder}: not a sweep folder (it holds {len(entries)} file(s) the sweep "
                              f"did not write, e.g. {sorted(entries)[0]!r}): give a new or empty folder")
        try:
            marker.write_text("written by inpipe sweep: results and the point store of one sweep\n",
                              encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"{self.folder}: cannot write the sweep folder ({exc.strerror or exc})") from None

    def load(self) -> dict[str, dict[str, Any]]:
        """Rows already finished that pass their checks, by point id (the last valid row of an id wins)."""
        rows: dict[str, dict[str, Any]] = {}
        self.rejected, self.unreadable = {}, 0
        if self.legacy_path.is_file():
            self._load_legacy(rows)
        for path in chunk_paths(self.folder):
            self._sequence = max(self._sequence, int(path.name.split("-", 1)[0]))
            self._load_chunk(path, rows)
        return rows

    def _accept(self, row: Any, rows: dict[str, dict[str, Any]], problem: str | None = None) -> None:
        problem = problem or _row_problem(row)
        point = row.get("point_id") if isinstance(row, dict) else None
        if problem is None:
            rows[point] = row
            self.rejected.pop(point, None)
        elif isinstance(point, str) and point not in rows:
            self.rejected[point] = problem
        elif not isinstance(point, str):
            self.unreadable += 1

    def _load_chunk(self, path: Path, rows: dict[str, dict[str, Any]]) -> None:
        import pyarrow as pa
        import pyarrow.ipc as ipc

        try:
            data = path.read_bytes()
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read the sweep store ({exc.strerror or exc})") from None
        damaged = hashlib.sha256(data).hexdigest() != _CHUNK.fullmatch(path.name).group(2)
        try:
            table = ipc.open_file(pa.py_buffer(data)).read_all()
            chunk_rows = _rows(table)
        except (pa.ArrowException, OSError, ValueError, TypeError, UnicodeDecodeError):
            self.unreadable += 1
            return
        for row in chunk_rows:
            self._accept(row, rows, "checksum mismatch" if damaged else None)

    def _load_legacy(self, rows: dict[str, dict[str, Any]]) -> None:
        try:
            with self.legacy_path.open("rb") as handle:
                for raw in handle:
                    self._read_legacy_line(raw, rows)
        except OSError as exc:
            raise ConfigError(f"{self.legacy_path}: cannot read the sweep store ({exc.strerror or exc})") from None

    def _read_legacy_line(self, raw: bytes, rows: dict[str, dict[str, Any]]) -> None:
        if not raw.strip():
            return
        try:
            # Bytes that are not UTF-8 become U+FFFD: the row then fails its checksum (rows were written as ASCII).
            encoded = json.loads(raw.decode("utf-8", errors="replace"))
        except (ValueError, RecursionError):
            if raw.endswith(b"\n"):  # a last line without its newline is a write cut short: expected, not counted
                self.unreadable += 1
            return
        problem = _legacy_problem(encoded)
        row = encoded
        if problem is None:
            try:
                row = {k: _decode(v) for k, v in encoded.items() if k != _CHECKSUM}
            except (TypeError, ValueError):  # a float code that is not a float: not a row this code wrote
                problem = "unreadable value"
        self._accept(row, rows, problem)

    def __enter__(self) -> PointStore:
        try:
            self.path.mkdir(exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"{self.path}: cannot write the sweep store ({exc.strerror or exc})") from None
        if not self._sequence:
            self._sequence = max((int(p.name.split("-", 1)[0]) for p in chunk_paths(self.folder)), default=0)
        self._open = True
        return self

    def append(self, rows: Iterable[dict[str, Any]]) -> Path | None:
        """Write ``rows`` as the next chunk; return its path (None for no rows)."""
        import pyarrow as pa
        import pyarrow.ipc as ipc

        rows = list(rows)
        if not rows:
            return None
        table = _table(rows)
        sink = pa.BufferOutputStream()
        with ipc.new_file(sink, table.schema) as writer:
            writer.write_table(table)
        data = sink.getvalue().to_pybytes()
        self._sequence += 1
        target = self.path / f"{self._sequence:06d}-{hashlib.sha256(data).hexdigest()}.arrow"
        try:
            fd, temporary = tempfile.mkstemp(prefix=".chunk-", suffix=".tmp", dir=self.path)
        except OSError as exc:
            raise ConfigError(f"{self.path}: cannot write the sweep store ({exc.strerror or exc})") from None
        try:
            with os.fdopen(fd, "wb") as handle:
                handle.write(data)
            os.replace(temporary, target)  # a killed process leaves a whole chunk or none
        except OSError as exc:
            with contextlib.suppress(OSError):
                os.unlink(temporary)
            raise ConfigError(f"{target}: cannot write the sweep store ({exc.strerror or exc})") from None
        self._written.append(target)
        return target

    def __exit__(self, *exc) -> None:
        # Once a sweep ends, its chunks are on disk (a power loss before could only damage the newest ones, which
        # then fail their checksum and are evaluated again).
        for path in self._written:
            with contextlib.suppress(OSError):
                fd = os.open(path, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)
        self._written = []
        self._open = False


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


def write_results(frame: pd.DataFrame, folder: Path, *, csv: bool = False) -> list[Path]:
    """``results.parquet`` (and ``results.csv`` when ``csv``) in ``folder``, each written to a temporary name in the
    folder, then renamed (a name of its own: two runs into one folder never write the same temporary file)."""
    folder = Path(folder)
    written = []
    writers = [("results.parquet", lambda p: frame.to_parquet(p, index=False))]
    if csv:
        writers.append(("results.csv", lambda p: frame.to_csv(p, index=False)))
    for name, writer in writers:
        target = folder / name
        try:
            fd, temporary = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=folder)
            os.close(fd)
            try:
                writer(temporary)
                os.replace(temporary, target)
            finally:
                with contextlib.suppress(OSError):
                    os.unlink(temporary)
        except OSError as exc:  # e.g. a folder in the way of results.csv: the user's folder, not a bug
            raise ConfigError(f"{target}: cannot write the sweep results ({exc.strerror or exc})") from None
        written.append(target)
    return written
