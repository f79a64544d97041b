"""Where the toolkit keeps its caches (ground floor: every layer may ask, none is imported for it).

``$INPIPE_CACHE_DIR`` when set, else the platform's user cache directory
(``platformdirs.user_cache_dir("inpipe-design")``). The model cache (the generated code of the symbolic
derivation and its compiled library) lives in ``<root>/dynamics``, or in ``$INPIPE_DYNAMICS_CACHE_DIR`` when that is
set (one derived model shared by projects with their own step caches); the step cache in ``<root>/steps``.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_root", "dynamics_cache_folder", "DYNAMICS_CACHE_VARIABLE", "untrusted_reason"]

#: The model cache's own folder, when it is not ``<cache root>/dynamics``.
DYNAMICS_CACHE_VARIABLE = "INPIPE_DYNAMICS_CACHE_DIR"


def cache_root() -> Path:
    """The cache directory: ``INPIPE_CACHE_DIR`` when set, else the user's cache directory."""
    configured = os.environ.get("INPIPE_CACHE_DIR", "").strip()
    if configured:
        _check_length(configured)
        return Path(configured)
    import platformdirs

    return Path(platformdirs.user_cache_dir("inpipe-design"))


def dynamics_cache_folder() -> Path:
    """The model cache folder: ``INPIPE_DYNAMICS_CACHE_DIR`` when set, else ``<cache root>/dynamics``."""
    configured = os.environ.get(DYNAMICS_CACHE_VARIABLE, "").strip()
    if configured:
        _check_length(configured, DYNAMICS_CACHE_VARIABLE)
        return Path(configured)
    return cache_root() / "dynamics"


def _check_length(configured: str, variable: str = "INPIPE_CACHE_DIR") -> None:
    """A cache path the file system cannot hold is the user's setting, not a bug: say so before it is used."""
    from inpipe_design.errors import ConfigError

    longest_name, longest_path = 255, 4096  # Linux NAME_MAX, PATH_MAX; the entries add their own names
    shown = configured if len(configured) <= 60 else configured[:57] + "..."
    if len(os.fsencode(configured)) > longest_path - 200:
        raise ConfigError(f"{variable} = {shown!r}: {len(configured)} characters; give a path of at most "
                          f"{longest_path - 200}")
    for part in Path(configured).parts:
        if len(os.fsencode(part)) > longest_name:
            raise ConfigError(f"{variable} = {shown!r}: a folder name of {len(part)} characters; at most "
                              f"{longest_name} are allowed")


def untrusted_reason(path: Path) -> str | None:
    """Why code (a compiled library, a generated module) must not be loaded from ``path``; None when it may.

    It may when ``path`` (a file or a folder) belongs to this user and no one else can write it (callers check a
    library and its folder): a library another user could replace is never loaded.
    """
    if not hasattr(os, "getuid"):  # no POSIX owners (Windows): the user's own profile folder is the boundary
        return None
    import stat

    uid = os.getuid()
    for item in (Path(path),):
        try:
            info = os.lstat(item)
        except OSError as exc:
            return f"{item}: {exc.strerror or exc}"
        if stat.S_ISLNK(info.st_mode):
            return f"{item} is a link"
        if info.st_uid != uid:
            return f"{item} belongs to another user"
        if info.st_mode & 0o022:
            return f"{item} is writable by others"
    return None
