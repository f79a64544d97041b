"""Shared by the design, check and report tests: independent per-step results, one cache folder.

``steps_alone`` runs each step through the registry's own ``run_until`` (not the runner under test)
and memoizes it for the whole session, since the simulation step makes a chain run take seconds.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from inpipe_design.config import load_config
from inpipe_design.pipeline import design as registry

__all__ = ["steps_alone", "shared_cache_folder", "chain_steps", "ProgressRecorder"]

_ALONE: dict[tuple, dict] = {}


def chain_steps(path: Path, overrides: tuple[str, ...] = ()) -> list[str]:
    """The steps a whole-chain run (``inpipe design``/``check`` without ``steps``) of the design runs, in order."""
    config = load_config(path, list(overrides))
    return [spec.name for spec in registry.all_steps() if spec.enabled(config)]


def steps_alone(path: Path, overrides: tuple[str, ...] = ()) -> dict:
    """Every step's result of the whole chain (:func:`chain_steps`) of the design at ``path`` with ``overrides``."""
    # the file's content is part of the key: a design file edited during the session is not served stale
    chain = chain_steps(path, overrides)
    key = (str(path), hashlib.sha256(Path(path).read_bytes()).hexdigest(), overrides, tuple(chain))
    if key not in _ALONE:
        config = load_config(path, list(overrides))
        done: dict = {}
        for name in reversed(chain):  # the last steps first: their runs cover the upstream ones
            if name not in done:
                done.update(registry.run_until(config, name))
        _ALONE[key] = {name: done[name] for name in chain}
    return _ALONE[key]


def shared_cache_folder(tmp_path_factory) -> Path:
    """One INPIPE_CACHE_DIR for the session's design/check/report tests (step cache and derivation)."""
    folder = tmp_path_factory.getbasetemp() / "issue6-shared-cache"
    folder.mkdir(exist_ok=True)
    return folder


class ProgressRecorder:
    """A progress display (``sim.progress.reporting``) that records its calls: ("begin", label, total),
    ("advance", done), ("end",)."""

    def __init__(self):
        self.events = []

    def begin(self, label, total):
        self.events.append(("begin", label, total))

    def advance(self, done):
        self.events.append(("advance", done))

    def end(self):
        self.events.append(("end",))
