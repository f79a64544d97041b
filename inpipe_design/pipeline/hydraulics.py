"""An EPANET network through WNTR: its pipes (SI, WNTR converts the .inp units), node coordinates, the pipe graph
and the pipes' flow speeds at every report step of EPANET's extended-period simulation.

WNTR (``pip install 'inpipe-design[network]'``) is imported only here, when a network is loaded.
"""

from __future__ import annotations

import os
import tempfile
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from inpipe_design.errors import ConfigError

__all__ = ["NetworkHydraulics", "WNTR_PIP_LINE", "import_wntr", "network_path", "load_network", "network_fingerprint"]

#: What to install for the network commands.
WNTR_PIP_LINE = "pip install 'inpipe-design[network]' (or pip install wntr networkx six)"


@dataclass
class NetworkHydraulics:
    """The pipes of a network and their flows [SI], from WNTR and EPANET.

    ``speed_m_per_s[k, i]`` is |v| of pipe i at report step k (time ``times_s[k]``); the flows hold between report
    steps and repeat every ``period_steps`` steps (the simulated duration; 1 for a single snapshot).
    """

    name: str
    source: str
    pipes: tuple[str, ...]
    start_nodes: tuple[str, ...]
    end_nodes: tuple[str, ...]
    diameter_m: np.ndarray
    length_m: np.ndarray
    times_s: np.ndarray
    speed_m_per_s: np.ndarray
    report_step_s: float
    period_steps: int
    coordinates: dict[str, tuple[float, float]]
    graph: Any  # networkx MultiDiGraph of WNTR (every link, keyed by its EPANET id)

    @property
    def peak_speed_m_per_s(self) -> np.ndarray:
        """Largest |v| of each pipe over the simulated duration [m/s]."""
        return self.speed_m_per_s.max(axis=0)

    @property
    def hours(self) -> np.ndarray:
        """Report times [h]."""
        return self.times_s / 3600.0

    def step_at(self, time_s: float) -> int:
        """The report step whose flows hold at ``time_s`` [s] after the start; past the last step, wrapped."""
        step = max(int(np.floor((time_s - self.times_s[0]) / self.report_step_s + 1e-9)), 0)
        return step if step < len(self.times_s) else step % self.period_steps


def import_wntr(key: str = "NETWORK"):
    """The ``wntr`` module, or a :class:`ConfigError` naming ``key`` and the pip line."""
    try:
        import networkx  # noqa: F401
        import wntr
    except ImportError:
        raise ConfigError(f"{key}: reading an EPANET network needs WNTR: {WNTR_PIP_LINE}") from None
    return wntr


def network_path(spec: str, *, key: str = "NETWORK", base_dir: str | Path | None = None) -> Path:
    """The .inp file of ``spec``: a path (relative to ``base_dir``, then to the working folder) or a library name."""
    candidates = [Path(spec)]
    if base_dir is not None and not Path(spec).is_absolute():
        candidates.insert(0, Path(base_dir) / spec)
    for path in candidates:
        if path.is_file():
            return path
    wntr = import_wntr(key)
    library = wntr.library.model_library
    if spec in library.model_name_list:
        return Path(library.get_filepath(spec))
    if spec.lower().endswith(".inp") or os.sep in spec or "/" in spec:
        raise ConfigError(f"{key} = {spec!r}: no such .inp file")
    names = ", ".join(sorted(library.model_name_list))
    raise ConfigError(f"{key} = {spec!r}: neither an .inp file nor a network of WNTR's library ({names})")


def _wntr_line_number(exc: BaseException) -> int | None:
    """The .inp line WNTR was reading when it raised: its own ``line_num``, else the reader's ``lnum``."""
    line = getattr(exc, "line_num", None)
    if line:
        return int(line)
    found = None
    for frame, _ in traceback.walk_tb(exc.__traceback__):
        if "wntr" in frame.f_code.co_filename and "lnum" in frame.f_locals:
            found = frame.f_locals["lnum"]
    return int(found) if isinstance(found, int) else None


def _read_model(wntr, path: Path, key: str):
    try:
        return wntr.network.WaterNetworkModel(str(path))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{key} = {str(path)!r}: cannot read the file ({exc})") from None
    except Exception as exc:  # noqa: BLE001 - WNTR raises many kinds for a malformed file
        line = _wntr_line_number(exc)
        where = f"{path}:{line}" if line else str(path)
        detail = str(exc).strip() or type(exc).__name__
        raise ConfigError(f"{key} = {where}: not a valid EPANET .inp file ({detail})") from None


def load_network(spec: str, *, key: str = "NETWORK", base_dir: str | Path | None = None) -> NetworkHydraulics:
    """Load the network ``spec`` (file or WNTR library name) and run EPANET's hydraulics over its duration."""
    wntr = import_wntr(key)
    path = network_path(spec, key=key, base_dir=base_dir)
    model = _read_model(wntr, path, key)
    pipes = tuple(model.pipe_name_list)
    if not pipes:
        raise ConfigError(f"{key} = {spec!r}: the network has no pipes")
    with tempfile.TemporaryDirectory(prefix="inpipe-epanet-") as folder:
        try:
            results = wntr.sim.EpanetSimulator(model).run_sim(file_prefix=os.path.join(folder, "network"))
        except Exception as exc:  # noqa: BLE001 - EPANET's own errors: the network does not solve
            raise ConfigError(f"{key} = {spec!r}: EPANET cannot solve the network's hydraulics ({exc})") from None
    velocity = results.link["velocity"]
    speeds = np.abs(velocity[list(pipes)].to_numpy(dtype=float))
    times = velocity.index.to_numpy(dtype=float)
    step = float(model.options.time.report_timestep or model.options.time.hydraulic_timestep or 3600.0)
    duration = float(model.options.time.duration)
    period = max(int(round(duration / step)), 1) if duration > 0 else 1
    links = [model.get_link(name) for name in pipes]
    coordinates = {name: tuple(float(c) for c in model.get_node(name).coordinates) for name in model.node_name_list}
    return NetworkHydraulics(
        name=Path(path).stem, source=str(path), pipes=pipes,
        start_nodes=tuple(link.start_node_name for link in links),
        end_nodes=tuple(link.end_node_name for link in links),
        diameter_m=np.array([link.diameter for link in links], dtype=float),
        length_m=np.array([link.length for link in links], dtype=float),
        times_s=times, speed_m_per_s=speeds, report_step_s=step, period_steps=period, coordinates=coordinates,
        graph=model.to_graph())


def network_fingerprint(spec: str, *, base_dir: str | Path | None = None) -> str:
    """What identifies a network for the step cache: the library name, or the .inp file's sha256."""
    import hashlib

    for path in ([Path(base_dir) / spec] if base_dir is not None else []) + [Path(spec)]:
        if path.is_file():
            return "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()
    return f"name:{spec}"
