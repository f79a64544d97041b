"""Checks of the paths a command reads and writes, made before anything is opened or computed.

A FIFO, a device or a socket given as a design file (or as an output) would block or stream forever, so a
path is refused by its type (``os.stat``) before it is opened; an output path that cannot be written is refused
before the run computes anything (one probe folder made and removed where the output goes).
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from inpipe_design.errors import ConfigError

__all__ = ["check_input_file", "check_name_lengths", "check_output_file", "check_output_folder", "special_kind"]


def special_kind(mode: int) -> str | None:
    """'a FIFO', 'a device', 'a socket' for a special file's ``st_mode``; None for a file, folder or link."""
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return None


def check_input_file(path: Path, what: str = "design file") -> None:
    """Refuse a special file before it is opened (reading a FIFO blocks until a writer comes)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return  # missing or unreadable: the reader's own message names it
    kind = special_kind(mode)
    if kind is not None:
        raise ConfigError(f"{path}: is {kind}, not a {what}; give a regular file")


def check_name_lengths(path: Path, option: str) -> None:
    """Each component of ``path`` at most the file system's name length (else ConfigError naming the option)."""
    try:
        limit = os.pathconf("/", "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    for part in Path(path).parts:
        if len(os.fsencode(part)) > limit:
            shown = f"{option} {str(path)[:60]}..." if option else f"{str(path)[:60]}..."
            raise ConfigError(f"{shown}: a file or folder name of {len(part)} characters; at most {limit} are "
                              "allowed")


def _probe(folder: Path, option: str, shown: Path) -> None:
    """Make and remove one folder in the nearest existing ancestor of ``folder``; ConfigError when that fails."""
    existing = Path(folder)
    while not existing.exists() and existing != existing.parent:
        if existing.is_symlink():
            raise ConfigError(f"{option} {shown}: {existing} is a link to nothing; give a folder that exists "
                              "or a new path")
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"{option} {shown}: {existing} is a file, not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".inpipe-probe-", dir=existing))
    except OSError as exc:
        raise ConfigError(f"{option} {shown}: cannot write there ({exc.strerror or exc})") from None


def check_output_file(path: Path, option: str = "--out") -> None:
    """An output file: not a special file, not a folder, not a link to nothing, in a folder that can be written."""
    path = Path(path)
    check_name_lengths(path, option)
    try:
        link = path.is_symlink()
        mode = os.stat(path).st_mode if path.exists() else None
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{option} {path}: cannot use this path ({getattr(exc, 'strerror', None) or exc})") from None
    if link and mode is None:
        raise ConfigError(f"{option} {path}: is a link to nothing (it points to {os.readlink(path)}); writing "
                          "through it would create a file elsewhere: remove the link or give another path")
    if mode is not None:
        kind = special_kind(mode)
        if kind is not None:
            raise ConfigError(f"{option} {path}: is {kind}, not a regular file")
        if stat.S_ISDIR(mode):
            raise ConfigError(f"{option} {path}: is a folder; give a file name")
    _probe(path.parent, option, path)


def check_output_folder(path: Path, option: str = "--out", *, replaced: bool = True) -> None:
    """An output folder: a folder (or new), and writable where the writer works.

    ``replaced``: the folder is replaced as a whole (built next to it: its parent must be writable); else its files
    are written inside it.
    """
    path = Path(path)
    check_name_lengths(path, option)
    try:
        mode = os.stat(path).st_mode if path.exists() else None
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{option} {path}: cannot use this path ({getattr(exc, 'strerror', None) or exc})") from None
    if mode is None and path.is_symlink():
        raise ConfigError(f"{option} {path}: is a link to nothing (it points to {os.readlink(path)}); remove the "
                          "link or give another folder")
    if mode is not None and not stat.S_ISDIR(mode):
        kind = special_kind(mode) or "a file"
        raise ConfigError(f"{option} {path}: is {kind}, not a folder; give a new folder or one it wrote before")
    real = path.resolve() if mode is not None and path.is_symlink() else path  # a link: its folder is written
    if mode is not None:  # written into (and, when replaced, renamed: an immutable folder refuses both)
        _probe(real, option, path)
    if mode is None or replaced:
        _probe(real.parent, option, path)
