"""Writing a step's files (JSON, CSV, PNG) into an output folder, atomically.

Everything is first written into a hidden staging folder next to the target; only when every file
was written are they moved into place (``os.replace``, atomic per file on one file system). A failure
midway leaves the target folder as it was.
"""

from __future__ import annotations

import ctypes
import glob
import json
import math
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Iterable
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from inpipe_design.pipeline.result import StepResult

__all__ = ["JSON_INFINITY", "OUTPUT_MARKER", "check_output_target", "to_jsonable", "dumps_json", "staged_folder",
           "swapped_folder", "write_step_files"]


#: How JSON documents write an infinite number (JSON has no literal for it): a string, so a reader can tell it
#: from a missing value (NaN, written as null). docs/report.md, "JSON".
JSON_INFINITY = "inf"


def to_jsonable(value: Any, *, keep_nonfinite: bool = False) -> Any:
    """Plain JSON types: numpy -> Python, inf -> ``"inf"`` / ``"-inf"``, NaN -> None, tuples -> lists,
    dataclass-like via to_dict.

    ``keep_nonfinite`` keeps NaN/inf floats (for text such as the calculation sheet, where an infinite
    gain margin must read ``inf``, not ``None``).
    """
    def plain(item: Any) -> Any:
        return to_jsonable(item, keep_nonfinite=keep_nonfinite)

    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    np = sys.modules.get("numpy")  # no numpy loaded: no numpy values (config commands start without it)
    if np is not None and isinstance(value, np.ndarray):
        return plain(value.tolist())
    if np is not None and isinstance(value, np.generic):
        return plain(value.item())
    if isinstance(value, float):
        if keep_nonfinite or math.isfinite(value):
            return value
        if math.isinf(value):  # infinite (a gain margin of a loop that never crosses -180 deg): not missing
            return JSON_INFINITY if value > 0 else f"-{JSON_INFINITY}"
        return None
    if isinstance(value, complex):
        return [plain(value.real), plain(value.imag)]
    if hasattr(value, "to_dict"):
        return plain(value.to_dict())
    if isinstance(value, Path):
        return str(value)
    return value


def dumps_json(document: Any) -> str:
    return json.dumps(to_jsonable(document), indent=2, allow_nan=False)


@contextmanager
def staged_folder(target: Path):
    """Yield a staging folder; on success move its files into ``target``, on failure drop it."""
    target = Path(target)
    created = not target.exists()
    target.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".staging-", dir=target))
    try:
        yield staging
        for path in sorted(staging.rglob("*")):
            if path.is_file():
                dest = target / path.relative_to(staging)
                dest.parent.mkdir(parents=True, exist_ok=True)
                os.replace(path, dest)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        if created and not any(target.iterdir()):
            target.rmdir()  # a failed run leaves no empty folder behind it made
        raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _exchange(first: Path, second: Path) -> bool:
    """Swap two folders in one atomic step (Linux ``renameat2(RENAME_EXCHANGE)``); False when unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):  # no glibc >= 2.28
        return False
    at_fdcwd, rename_exchange = -100, 2
    status = renameat2(at_fdcwd, os.fsencode(first), at_fdcwd, os.fsencode(second), rename_exchange)
    return status == 0  # EINVAL (file system without it), ENOSYS: fall back to two renames


#: Written into a folder while this module builds it (removed before the swap): only a folder holding it is
#: ever taken for a killed run's leftover, so a user's own ``.<name>.partial-...`` folder is never deleted.
BUILDING_MARKER = ".inpipe-building"
#: Written into the previous folder just before it is moved aside by the two-rename swap: only a folder holding
#: it is ever restored as the orphan of a killed run.
ASIDE_MARKER = ".inpipe-aside"
#: The random part ``tempfile.mkdtemp`` appends to a prefix.
_TEMP_SUFFIX = re.compile(r"[a-z0-9_]{8}")


def _ours(folder: Path, kind: str, target: Path, marker: str) -> bool:
    """Whether ``folder`` is a ``.<name>.<kind>-XXXXXXXX`` folder this module made (name pattern and marker)."""
    prefix = f".{target.name}.{kind}-"
    return (folder.name.startswith(prefix) and _TEMP_SUFFIX.fullmatch(folder.name[len(prefix):]) is not None
            and not folder.is_symlink() and folder.is_dir() and (folder / marker).is_file())


def stale_partials(target: Path) -> list[Path]:
    """``.<name>.partial-*`` folders next to ``target`` left by runs that were killed while building (SIGKILL
    skips the clean-up): made by this module (they hold :data:`BUILDING_MARKER`) and older than this process,
    so no running writer of this process owns them."""
    started = _process_start_time()
    return [p for p in target.parent.glob(f".{glob.escape(target.name)}.partial-*")
            if _ours(p, "partial", target, BUILDING_MARKER) and p.stat().st_mtime < started]


def _process_start_time() -> float:
    """Wall-clock start of this process [s since the epoch] (Linux /proc; else a minute ago)."""
    import time

    try:
        ticks = int(Path(f"/proc/{os.getpid()}/stat").read_text().rsplit(")", 1)[1].split()[19])
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return time.time() - uptime + ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return time.time() - 60.0


def _restore_orphaned(target: Path) -> None:
    """A run killed between the two renames of the fallback swap left ``target`` absent and the previous
    folder aside as ``.<name>.old-*``: put it back before anything else."""
    if target.exists():
        return
    orphans = sorted((p for p in target.parent.glob(f".{glob.escape(target.name)}.old-*")
                      if _ours(p, "old", target, ASIDE_MARKER)), key=lambda p: p.stat().st_mtime)
    if orphans:
        os.replace(orphans[-1], target)
        (target / ASIDE_MARKER).unlink(missing_ok=True)


@contextmanager
def swapped_folder(target: Path):
    """Yield a fresh sibling folder; on success it replaces ``target`` as a whole, on failure it is dropped.

    On Linux the swap is one atomic exchange of the two folders; elsewhere (or on a file system without
    it) it is two renames on one file system (old folder aside, new folder into place), and a folder
    left aside by a run killed between them is restored by the next run. Then the old folder is deleted,
    so ``target`` is the previous complete folder or the new complete one; an error or Ctrl-C while the
    folder is built leaves ``target`` untouched.
    """
    target = Path(target)
    if target.is_symlink():
        # a link to a report folder: the folder it names is replaced, the link stays (swapping the link itself
        # would turn it into a folder and leave a .<link>.partial-* link behind that rmtree cannot remove)
        target = target.resolve()
    target.parent.mkdir(parents=True, exist_ok=True)
    _restore_orphaned(target)
    for stale in stale_partials(target):  # left by a killed run: never complete, never the report
        shutil.rmtree(stale, ignore_errors=True)
    building = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(building, 0o777 & ~umask)  # mkdtemp makes it private; a report folder is an ordinary folder
    try:
        (building / BUILDING_MARKER).write_text("inpipe-design: a folder being built\n", encoding="utf-8")
        yield building
        (building / BUILDING_MARKER).unlink()
    except BaseException:
        shutil.rmtree(building, ignore_errors=True)
        raise
    if target.exists():
        # the previous folder goes to the building folder's name: marked, a run killed before its removal leaves
        # a partial the next run may delete
        marked = _mark(target / BUILDING_MARKER)
        if _exchange(building, target):
            shutil.rmtree(building, ignore_errors=True)  # now holds the previous folder
            return
        if marked:
            (target / BUILDING_MARKER).unlink(missing_ok=True)
    aside = None
    try:
        if target.exists():
            aside = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
            aside.rmdir()  # only the unique name is wanted; rename needs it absent
            (target / ASIDE_MARKER).write_text("inpipe-design: the previous folder, moved aside\n", encoding="utf-8")
            os.replace(target, aside)
        os.replace(building, target)
    except BaseException:
        if aside is not None and aside.exists() and not target.exists():
            os.replace(aside, target)
        if target.is_dir():
            (target / ASIDE_MARKER).unlink(missing_ok=True)
        shutil.rmtree(building, ignore_errors=True)
        raise
    if aside is not None:
        shutil.rmtree(aside, ignore_errors=True)


def _mark(path: Path) -> bool:
    try:
        path.write_text("inpipe-design: a folder being swapped\n", encoding="utf-8")
    except OSError:  # a marker only lets a later run clean up: its absence costs a leftover, never data
        return False
    return True


#: Written into every folder a step command's ``--out`` fills: files are only ever written into a folder that holds
#: it (or a new or empty one), so a user's own files of the same names are never overwritten.
OUTPUT_MARKER = ".inpipe-output"
#: The report folder's marker (report/folder.py); a step command may add its files to a report folder.
_REPORT_MARKER = ".inpipe-report"


def check_output_target(target: Path) -> None:
    """``target`` is new, empty or a folder this toolkit wrote into (it holds a marker); else ConfigError."""
    from inpipe_design.errors import ConfigError

    target = Path(target)
    if not target.is_dir() or not any(target.iterdir()):
        return
    if (target / OUTPUT_MARKER).is_file() or (target / _REPORT_MARKER).is_file():
        return
    raise ConfigError(f"--out {target}: the folder holds files this toolkit did not write (no {OUTPUT_MARKER} "
                      "marker); they could be overwritten, so give a new or empty folder")


def write_step_files(target: Path, results: Iterable[StepResult], document: dict, json_name: str) -> list[Path]:
    """Write the JSON document, every table (CSV) and every figure (PNG) of ``results`` into ``target``."""
    check_output_target(target)
    written = []
    with staged_folder(target) as staging:
        (staging / OUTPUT_MARKER).write_text("inpipe-design output folder: commands write only into folders that "
                                             "hold this file\n", encoding="utf-8")
        (staging / json_name).write_text(dumps_json(document) + "\n", encoding="utf-8")
        written.append(target / json_name)
        for result in results:
            for name, table in result.tables.items():
                table.to_csv(staging / name, index=False)
                written.append(target / name)
            for name, draw in result.figures.items():
                draw(staging / name)
                written.append(target / name)
    return written
