"""The design chain: an ordered registry of steps, each consuming its upstream steps' results.

To add a step, append one :class:`StepSpec` to ``STEPS`` (in chain order). ``config_keys`` lists
the config key paths (sections or leaves) the step reads itself; a step's cache key is the hash of
those values plus the cache keys of the steps it ``needs``, so changing only the LQR weights does
not redo the symbolic work.
"""

from __future__ import annotations

import hashlib
import importlib
import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from inpipe_design.config.loader import config_to_si_dict
from inpipe_design.config.schema import DesignConfig
from inpipe_design.pipeline.battery import BATTERY_CONFIG_KEYS, run_battery
from inpipe_design.pipeline.drag import DRAG_CONFIG_KEYS, run_drag
from inpipe_design.pipeline.motor import MOTOR_CONFIG_KEYS, run_motor
from inpipe_design.pipeline.pid import run_pid
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.spring import run_spring
from inpipe_design.pipeline.step_keys import (
    DYNAMICS_CONFIG_KEYS,
    NETWORK_CONFIG_KEYS,
    REGION_CONFIG_KEYS,
    SIMULATE_CONFIG_KEYS,
)

__all__ = ["StepSpec", "STEPS", "STEP_ORDER", "EXTRA_STEPS", "all_steps", "step_spec", "run_step", "run_until",
           "step_cache_key",
           "steps_with_needs"]


@dataclass(frozen=True)
class StepSpec:
    """One step of the chain.

    ``run(config, **inputs)`` gets the typed payload of each step it ``needs``, as a keyword argument named
    after that step (``run_spring(config, drag=DragResult(...))``), and returns a :class:`StepResult`.
    """

    name: str
    run: Callable[..., StepResult]
    needs: tuple[str, ...] = ()
    config_keys: tuple[str, ...] = ()
    description: str = ""
    #: a config key path to a bool: when false, a run of the whole chain (no ``steps``) leaves this step out
    enabled_by: str | None = None
    #: what else the step reads, as a string for its cache key (e.g. the hash of a file the design names)
    external_key: Callable[[DesignConfig], str] | None = None

    def enabled(self, config: DesignConfig) -> bool:
        """Whether a run of the whole chain includes this step."""
        if self.enabled_by is None:
            return True
        node = config
        for part in self.enabled_by.split("."):
            node = getattr(node, part, None)
        return bool(node)


@dataclass(frozen=True)
class DeferredRun:
    """A step's run function, imported from its module on the first call.

    The dynamics, LQR, simulation and region modules import the closed-loop simulation, scipy.linalg and
    scipy.integrate (about 0.4 s of start-up); a sweep or a command of the algebraic steps never calls them.
    """

    module: str
    function: str

    def __call__(self, *args, **kwargs) -> StepResult:
        return getattr(importlib.import_module(self.module), self.function)(*args, **kwargs)


run_dynamics = DeferredRun("inpipe_design.pipeline.dynamics", "run_dynamics")
run_lqr = DeferredRun("inpipe_design.pipeline.lqr", "run_lqr")
run_simulate = DeferredRun("inpipe_design.pipeline.simulate", "run_simulate")
run_region = DeferredRun("inpipe_design.pipeline.region", "run_region")
run_network = DeferredRun("inpipe_design.pipeline.network", "run_network")


def _mission_network(config: DesignConfig) -> str:
    """The network file (or library name) of the design's mission, for the network step's cache key."""
    from inpipe_design.pipeline.hydraulics import network_fingerprint

    if config.mission is None:
        return ""
    origin = Path(config.origin)
    return network_fingerprint(config.mission.network, base_dir=origin.parent if origin.is_file() else None)

STEPS: list[StepSpec] = [
    StepSpec("drag", run_drag, needs=(), config_keys=DRAG_CONFIG_KEYS,
             description="drag at the extreme flow and the traction per wheel (paper section III, Fig. 7)"),
    StepSpec("spring", run_spring, needs=("drag",), config_keys=("pipe", "robot", "spring", "pins"),
             description="spring stiffness for rolling without slip (paper section III.A)"),
    StepSpec("battery", run_battery, needs=("drag", "spring"), config_keys=BATTERY_CONFIG_KEYS,
             description="battery capacity and operation duration (paper Fig. 10, eq 18), the pack's terminal "
                         "voltage under load at nominal and end of discharge"),
    StepSpec("motor", run_motor, needs=("drag", "spring", "battery"), config_keys=MOTOR_CONFIG_KEYS,
             description="gear-motor operating point at the extreme condition (paper eqs 4-5) against the pack's "
                         "supply"),
    StepSpec("pid", run_pid, needs=("battery",),
             config_keys=("control.sample_time", "control.computation_delay", "control.supply_voltage", "control.pid",
                          "motor", "robot.mass", "robot.wheel_radius", "robot.number_of_wheels", "robot.inertia"),
             description="wheel-speed PID loops on the gear-motor model (paper eqs 4-5, section IV.B)"),
    StepSpec("dynamics", run_dynamics, needs=("spring", "motor"), config_keys=DYNAMICS_CONFIG_KEYS,
             description="Lagrangian model, A2/B2 at the upright pose, controllability (paper section IV.A, eqs 1-3, "
                         "19)"),
    StepSpec("lqr", run_lqr, needs=("dynamics",),
             config_keys=("control.lqr", "control.sample_time", "control.computation_delay"),
             description="LQR stabilizer K = R^-1 B2^T P, closed-loop poles, loop margins (paper eqs 21-24)"),
    StepSpec("simulate", run_simulate, needs=("drag", "dynamics", "lqr", "pid", "battery"),
             config_keys=SIMULATE_CONFIG_KEYS,
             description="nonlinear closed loop over the scenarios at their supply, criteria (paper section V, "
                         "Figs. 13, 15)"),
]
#: The default chain: what ``inpipe design`` (a run without ``steps``) runs, in this order.
STEP_ORDER = [s.name for s in STEPS]

#: Steps outside the default chain: run when named (``steps=[...]``, their own command) or when their
#: ``enabled_by`` key is true. They come after the chain.
EXTRA_STEPS: list[StepSpec] = [
    StepSpec("region", run_region, needs=("drag", "dynamics", "lqr", "pid", "battery"),
             config_keys=REGION_CONFIG_KEYS, enabled_by="region.in_design",
             description="region of attraction: a grid of initial tilts through the batched closed loop, each point "
                         "classified, the smallest unrecovered tilt against criteria.min_recoverable_tilt (issue 18)"),
    StepSpec("network", run_network, needs=("drag", "spring", "battery", "motor"), config_keys=NETWORK_CONFIG_KEYS,
             enabled_by="mission", external_key=_mission_network,
             description="inspection mission in an EPANET network: the pipes the robot can inspect, the coverage, "
                         "the shortest inspectable route, its energy and duration (docs/network.md)"),
]


def all_steps() -> list[StepSpec]:
    """The chain's steps, then the extra ones (read at call time: tests may replace :data:`STEPS`)."""
    return [*STEPS, *EXTRA_STEPS]


def step_spec(name: str) -> StepSpec:
    for spec in all_steps():
        if spec.name == name:
            return spec
    raise KeyError(f"unknown step {name!r}; steps: {', '.join(s.name for s in all_steps())}")


#: Config keys that change how a step computes, never its numbers (tests/sim_parallel_test.py).
RESULT_NEUTRAL_KEYS = (("simulation", "workers"),)


def _config_value(data: dict, path: str):
    node = data
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def step_cache_key(config: DesignConfig, name: str, _memo: dict | None = None) -> str:
    """Hash of the config values a step reads plus its upstream steps' keys."""
    memo = {} if _memo is None else _memo
    if name in memo:
        return memo[name]
    spec = step_spec(name)
    data = config_to_si_dict(config)
    for section, key in RESULT_NEUTRAL_KEYS:  # how a result is computed, not what it is: no new cache entry
        if isinstance(data.get(section), dict):
            data[section].pop(key, None)
    own = {path: _config_value(data, path) for path in spec.config_keys}
    upstream = {need: step_cache_key(config, need, memo) for need in spec.needs}
    if spec.external_key is not None:
        own["<external>"] = spec.external_key(config)
    text = json.dumps({"step": name, "config": own, "upstream": upstream}, sort_keys=True)
    memo[name] = hashlib.sha256(text.encode()).hexdigest()[:16]
    return memo[name]


def run_step(spec: StepSpec, config: DesignConfig, done: dict[str, StepResult]) -> StepResult:
    """Run one step on the payloads of the steps it needs (they must be in ``done``)."""
    return spec.run(config, **{need: done[need].payload for need in spec.needs})


def steps_with_needs(names: Iterable[str]) -> list[str]:
    """The named steps and every step they need (directly or through their upstream steps), in chain order."""
    wanted: set[str] = set()
    todo = list(names)
    while todo:
        name = todo.pop()
        if name not in wanted:
            wanted.add(name)
            todo.extend(step_spec(name).needs)
    return [spec.name for spec in all_steps() if spec.name in wanted]


def run_until(config: DesignConfig, last: str, *, include_last: bool = True,
              progress: Callable[[str, int, int], None] | None = None) -> dict[str, StepResult]:
    """Run the chain from the first step up to and including ``last``; return every step's result.

    Steps that ``last`` does not need (directly or through its upstream steps) are skipped.
    ``include_last=False`` runs only what ``last`` needs (its inputs).
    """
    wanted = steps_with_needs([last])
    if not include_last:
        wanted = steps_with_needs(step_spec(last).needs)
    done: dict[str, StepResult] = {}
    todo = [s for s in all_steps() if s.name in wanted]
    for index, spec in enumerate(todo):
        if progress is not None:
            progress(spec.name, index, len(todo))
        done[spec.name] = run_step(spec, config, done)
    return done
