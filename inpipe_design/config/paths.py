"""Where the toolkit keeps its caches (ground floor: every layer may ask, none is imported for it).

``$INPIPE_CACHE_DIR`` when set, else the platform's user cache directory
(``platformdirs.user_cache_dir("inpipe-design")``). The model cache lives in ``<root>/dynamics``, the
step cache in ``<root>/steps``.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_root"]


def cache_root() -> Path:
    """The cache directory: ``INPIPE_CACHE_DIR`` when set, else the user's cache directory."""
    configured = os.environ.get("INPIPE_CACHE_DIR", "").strip()
    if configured:
        _check_length(configured)
        return Path(configured)
    import platformdirs

    return Path(platformdirs.user_cache_dir("inpipe-design"))


def _check_length(configured: str) -> None:
    """A cache path the file system cannot hold is the user's setting, not a bug: say so before it is used."""
    from inpipe_design.errors import ConfigError

    longest_name, longest_path = 255, 4096  # Linux NAME_MAX, PATH_MAX; the entries add their own names
    shown = configured if len(configured) <= 60 else configured[:57] + "..."
    if len(os.fsencode(configured)) > longest_path - 200:
        raise ConfigError(f"INPIPE_CACHE_DIR = {shown!r}: {len(configured)} characters; give a path of at most "
                          f"{longest_path - 200}")
    for part in Path(configured).parts:
        if len(os.fsencode(part)) > longest_name:
            raise ConfigError(f"INPIPE_CACHE_DIR = {shown!r}: a folder name of {len(part)} characters; at most "
                              f"{longest_name} are allowed")
