"""Where the toolkit keeps its caches (ground floor: every layer may ask, none is imported for it).

``$INPIPE_CACHE_DIR`` when set, else the platform's user cache directory
(``platformdirs.user_cache_dir("inpipe-design")``). The model cache (the generated code of the symbolic
derivation and its compiled library) lives in ``<root>/dynamics``, or in ``$INPIPE_DYNAMICS_CACHE_DIR`` when that is
set (one derived model shared by projects with their own step caches); the step cache in ``<root>/steps``.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_root", "dynamics_cache_folder", "DYNAMICS_CACHE_VARIABLE"]

#: The model cache's own folder, when it is not ``<cache root>/dynamics``.
DYNAMICS_CACHE_VARIABLE = "INPIPE_DYNAMICS_CACHE_DIR"


def cache_root() -> Path:
    """The cache directory: ``INPIPE_CACHE_DIR`` when set, else the user's cache directory."""
    configured = os.environ.get("INPIPE_CACHE_DIR", "").strip()
    if configured:
        return Path(configured)
    import platformdirs

    return Path(platformdirs.user_cache_dir("inpipe-design"))


def dynamics_cache_folder() -> Path:
    """The model cache folder: ``INPIPE_DYNAMICS_CACHE_DIR`` when set, else ``<cache root>/dynamics``."""
    configured = os.environ.get(DYNAMICS_CACHE_VARIABLE, "").strip()
    if configured:
        return Path(configured)
    return cache_root() / "dynamics"
