"""Both engines over the same scenarios: the Lagrangian simulate step and its MuJoCo counterpart (docs/cosim.md).

The scenarios, metrics and margins are the simulate step's (``pipeline.simulate.run_simulate``); only the plant
integrator differs (``engine``). The comparison pairs each scenario's metrics of the two engines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from inpipe_design.config.schema import DesignConfig
from inpipe_design.cosim.loop import MujocoEngine
from inpipe_design.cosim.mjcf import CosimModelOptions
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.simulate import run_simulate

__all__ = ["CosimRun", "COMPARED_METRICS", "run_cosim", "mujoco_engine"]

#: Metrics put side by side (simulate's metric keys).
COMPARED_METRICS = ("band_entry_time_s", "body_rate_envelope_deg_per_s", "velocity_settling_time_s",
                    "velocity_steady_error", "peak_voltage_V", "driver_current_peak_A", "left_model_at_s")


@dataclass
class CosimRun:
    lagrangian: StepResult
    mujoco: StepResult
    comparison: list[dict]
    #: scenarios of the design left out of the co-simulation, each {"name", "reason"} (:func:`mujoco_unsupported`)
    skipped: list[dict] = field(default_factory=list)

    def to_json(self) -> dict:
        return {"engines": {"lagrangian": self.lagrangian.to_json(), "mujoco": self.mujoco.to_json()},
                "comparison": self.comparison, "skipped_scenarios": self.skipped}


def mujoco_unsupported(config: DesignConfig, scenario) -> str | None:
    """Why the MuJoCo engine cannot run ``scenario`` faithfully, or None.

    The MJCF model is built once from the design's model parameters at ``pipe.radius`` and ``pipe.inclination``,
    and its plant carries no external disturbance: a scenario with a disturbance, or with its own pipe radius or
    inclination, would silently run without them.
    """
    if scenario.disturbance is not None:
        return f"its {scenario.disturbance.kind} disturbance is not modelled in the MuJoCo engine"
    if scenario.pipe_radius is not None and scenario.pipe_radius != config.pipe.radius:
        return "its own pipe radius (the MJCF wall is built at pipe.radius)"
    if scenario.inclination is not None and scenario.inclination != config.pipe.inclination:
        return "its own inclination (the MJCF gravity is set from pipe.inclination)"
    return None


def mujoco_engine(config: DesignConfig, dynamics, options: CosimModelOptions = CosimModelOptions()) -> MujocoEngine:
    """The MuJoCo engine of a design: its model parameters, wheel inertia, wall friction and the lateral friction
    switch (the dynamics step sets mu_c = ``pipe.friction_coefficient`` when ``dynamics.lateral_friction`` is on,
    else 0; MuJoCo's wheel-wall pairs then get that coefficient across the rolling direction, docs/cosim.md)."""
    params = dynamics.params
    return MujocoEngine(params, wheel_inertia=config.robot.inertia.wheel, friction=config.pipe.friction_coefficient,
                        lateral_friction=bool(params.lateral_friction_coefficient > 0.0), options=options)


def _finite(value):
    return value if isinstance(value, (int, float)) and math.isfinite(value) else None


def run_cosim(config: DesignConfig, done: dict, *, scenarios=None, open_loop: bool = False,
              with_trace: bool = False, engine: MujocoEngine | None = None) -> CosimRun:
    """Run the scenarios in both engines; ``done`` holds the upstream step results (``run_until``).

    ``scenarios=None`` runs the design's scenarios that the MuJoCo engine can carry (the others are listed in
    ``skipped``); a named scenario it cannot carry is a :class:`ConfigError`.
    """
    skipped = []
    if scenarios is None:
        scenarios = []
        for s in config.scenarios:
            reason = mujoco_unsupported(config, s)
            if reason is None:
                scenarios.append(s)
            else:
                skipped.append({"name": s.name, "reason": reason})
        if not scenarios:
            raise ConfigError("scenarios: none of the design's scenarios can run in MuJoCo ("
                              + "; ".join(f"{x['name']}: {x['reason']}" for x in skipped) + ")")
    else:
        for s in scenarios:
            reason = mujoco_unsupported(config, s)
            if reason is not None:
                raise ConfigError(f"--scenario {s.name}: cannot co-simulate it: {reason}")
    args = (config, done["drag"].payload, done["dynamics"].payload, done["lqr"].payload, done["pid"].payload,
            done["battery"].payload)
    lagrangian = run_simulate(*args, scenarios=scenarios, open_loop=open_loop, with_trace=with_trace)
    engine = engine or mujoco_engine(config, done["dynamics"].payload)
    mujoco = run_simulate(*args, scenarios=scenarios, open_loop=open_loop, with_trace=with_trace, engine=engine)
    comparison = []
    for lag, mj in zip(lagrangian.summary["scenarios"], mujoco.summary["scenarios"], strict=True):
        row = {"name": lag["name"]}
        for key in COMPARED_METRICS:
            a, b = _finite(lag["metrics"].get(key)), _finite(mj["metrics"].get(key))
            row[key] = {"lagrangian": a, "mujoco": b,
                        "difference": (b - a) if a is not None and b is not None else None}
        comparison.append(row)
    return CosimRun(lagrangian, mujoco, comparison, skipped)
