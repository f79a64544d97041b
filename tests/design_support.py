"""Shared by the design, check and report tests: independent per-step results, one cache folder.

``steps_alone`` runs each step through the registry's own ``run_until`` (not the runner under test)
and memoizes it for the whole session, since the simulation step makes a chain run take seconds.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from inpipe_design.config import load_config
from inpipe_design.pipeline import design as registry

__all__ = ["steps_alone", "shared_cache_folder", "chain_steps", "ProgressRecorder", "write_contract_design",
           "DesignRunRecord"]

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
    folder = tmp_path_factory.getbasetemp() / "shared-step-cache"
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


#: What the contract design changes in configs/paper.yaml: no region map in the chain, three short scenarios (one
#: vectorized batch; three, so that the simulate sheet's scenario table has its column blocks) whose criteria a
#: 2-second run can meet (the bundled criteria judge body rates after a 2 s transient and give the velocity 5 s).
CONTRACT_CHANGES = {
    "name": "contract-robot",
    "description": "the bundled design with two 2-second scenarios and no region map (command-line contract tests)",
}
CONTRACT_SCENARIOS = [
    {"name": "tilted", "drag": "none", "phi0": "-2 deg", "psi0": "-1.5 deg", "velocity": "0.02 m/s",
     "duration": "2 s", "source": "contract design: a small initial tilt"},
    {"name": "level", "phi0": "0 deg", "psi0": "0 deg", "velocity": "0.02 m/s", "duration": "2 s",
     "source": "contract design: upright, with the design flow's drag"},
    {"name": "level-eod", "supply": "end_of_discharge", "phi0": "0 deg", "psi0": "0 deg", "velocity": "0.02 m/s",
     "duration": "2 s", "source": "contract design: upright at the end of discharge"},
]
CONTRACT_CRITERIA = {
    "transient_time": {"value": "1 s", "source": "contract design: body rates judged after 1 s"},
    "max_velocity_settling_time": {"value": "1.5 s", "source": "contract design: inside the 2 s runs"},
}


def write_contract_design(path: Path) -> Path:
    """Write the contract design (configs/paper.yaml with :data:`CONTRACT_CHANGES`) to ``path``; return it."""
    import yaml

    paper = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
    design = yaml.safe_load(paper.read_text(encoding="utf-8"))
    design.update(CONTRACT_CHANGES)
    design.setdefault("region", {})["in_design"] = False
    design["scenarios"] = [dict(s) for s in CONTRACT_SCENARIOS]
    design["criteria"] = {**design.get("criteria", {}), **CONTRACT_CRITERIA}
    path.write_text(yaml.safe_dump(design, sort_keys=False), encoding="utf-8")
    return path


class DesignRunRecord:
    """One finished ``inpipe design`` run: the design file, its report folder, the CLI result and overrides."""

    def __init__(self, path: Path, folder: Path, result, overrides: tuple[str, ...] = ()):
        self.path, self.folder, self.result, self.overrides = Path(path), Path(folder), result, overrides

    @property
    def document(self) -> dict:
        """``results.json`` of the folder."""
        import json

        return json.loads((self.folder / "results.json").read_text(encoding="utf-8"))
