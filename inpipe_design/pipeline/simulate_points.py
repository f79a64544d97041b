"""The simulate step of many design points in one vectorized closed loop (issue 14 item 3).

Each point's scenarios are grouped as the scalar step groups them (``pipeline.simulate.scenario_groups``). Groups
of every point that share a duration and the closed loop's shared settings (sample time, delay, sensors, observer,
integrator, tilt reference: ``sim.stack``) are stacked into one batch whose design quantities (mechanics
parameters, K, PID gains, motors, drag law, voltage limits) are per-run arrays, and integrated once by
``simulate_batch``. Each point then gets the StepResult the scalar step gives (``run_simulate``), its runs' traces
replayed from the stacked one in the order the step asks for them.

With the fixed-step integrator (``simulation.method`` RK4, the default for the frictionless plant) a run does not
depend on its batch, except through the number of steps per sample: a stacked batch takes the finest that any of
its points needs (``closed_loop.substeps_per_sample``). With an adaptive method the runs share its step control, so
the points' results differ from the scalar path's within the integrator's tolerance (docs/sweeps.md).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from inpipe_design.config.schema import DesignConfig
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.simulate import build_setup, run_simulate, scenario_groups
from inpipe_design.sim.closed_loop import BatchTrace, RunBatch, SimSetup, simulate_batch
from inpipe_design.sim.stack import SHARED_FIELDS, stack_setups

__all__ = ["simulate_points", "concat_runs", "take_runs", "shared_key"]

_NEEDS = ("drag", "dynamics", "lqr", "pid", "battery")


def concat_runs(batches: list[RunBatch], voltage_limits: list[float]) -> RunBatch:
    """One RunBatch of the runs of ``batches`` (one duration), in order; a batch without its own voltage limits
    gets its setup's ``voltage_limits[i]`` [V] (the stacked setup holds no single default)."""
    durations = {b.duration for b in batches}
    if len(durations) != 1:
        raise ValueError("runs of one stacked batch need one duration")

    def joined(name):
        return np.concatenate([getattr(b, name) for b in batches])

    limits = np.concatenate([b.voltage_limits(default) for b, default in zip(batches, voltage_limits, strict=True)])
    disturbances = tuple(d for b in batches for d in (b.disturbances or (None,) * b.size))
    errors = np.concatenate([b.estimate_error if b.estimate_error is not None else np.zeros((b.size, 2))
                             for b in batches])
    return RunBatch(joined("phi0"), joined("psi0"), joined("velocity"), durations.pop(), joined("drag_fluctuation"),
                    joined("seeds"), joined("drag_enabled"), limits, disturbances, errors)


def take_runs(trace: BatchTrace, runs: slice) -> BatchTrace:
    """The runs ``runs`` of a batch trace (every (T, B, ...) series and the per-run lost times)."""
    changes = {}
    for f in dataclasses.fields(trace):
        value = getattr(trace, f.name)
        if f.name in ("t", "integrator") or value is None:
            continue
        changes[f.name] = value[runs] if f.name == "lost_time" else value[:, runs]
    integrator = dict(trace.integrator, stacked_batch_size=trace.integrator.get("batch_size"),
                      batch_size=runs.stop - runs.start)
    return dataclasses.replace(trace, integrator=integrator, **changes)


def shared_key(setup: SimSetup) -> tuple:
    """What the setups of one stacked batch must share (``sim.stack``), as a key to pool them by."""
    gains = setup.pid_gains
    return (*(repr(getattr(setup, name)) for name in SHARED_FIELDS), setup.motors.model, setup.A2 is None,
            setup.B2 is None, gains.sample_time, repr(getattr(gains, "anti_windup", None)),
            tuple(sorted(setup.voltage_limits or ())), getattr(getattr(setup.mechanics, "model", None), "key", None))


class _Replay:
    """An engine for ``run_simulate`` that hands out precomputed traces in the order the step asks for them."""

    def __init__(self, traces: list[BatchTrace]):
        self.traces = list(traces)

    def __call__(self, setup: SimSetup, batch: RunBatch, *, open_loop: bool = False) -> BatchTrace:
        trace = self.traces.pop(0)
        if trace.q.shape[1] != batch.size or open_loop:
            raise RuntimeError("the stacked simulation's traces do not match the step's batches")
        return trace


def simulate_points(configs: list[DesignConfig], done: list[dict[str, StepResult]]) -> list:
    """The simulate step of each point (its StepResult, or the exception the scalar step raises for it).

    ``done[i]`` holds point i's results of the steps the simulation needs (drag, dynamics, lqr, pid, battery).
    """
    out: list = [None] * len(configs)
    plans: dict[int, list] = {}
    for i, (config, results) in enumerate(zip(configs, done, strict=True)):
        try:
            if not config.scenarios:
                raise ConfigError("no scenarios")
            inputs = {need: results[need].payload for need in _NEEDS}
            setup = build_setup(config, drag=inputs["drag"], dynamics=inputs["dynamics"], lqr=inputs["lqr"],
                                pid=inputs["pid"], battery=inputs["battery"])
            plans[i] = scenario_groups(config, setup, list(config.scenarios), dynamics=inputs["dynamics"],
                                       drag=inputs["drag"])
        except Exception:  # the scalar step raises it again, with its message
            out[i] = _scalar(config, results)
    # Pool the groups of every point that can share one closed loop.
    pools: dict[tuple, list[tuple[int, int]]] = {}
    for i, groups in plans.items():
        for g, group in enumerate(groups):
            pools.setdefault((group.batch.duration, shared_key(group.setup)), []).append((i, g))
    traces: dict[tuple[int, int], BatchTrace] = {}
    failed: set[int] = set()
    for members in pools.values():
        groups = [plans[i][g] for i, g in members]
        try:
            stacked = stack_setups([group.setup for group in groups], [group.batch.size for group in groups])
            trace = simulate_batch(stacked, concat_runs([group.batch for group in groups],
                                                        [group.setup.voltage_limit for group in groups]))
        except Exception:  # e.g. a disturbance a run cannot carry: its point takes the scalar path
            failed.update(i for i, _ in members)
            continue
        start = 0
        for (i, g), group in zip(members, groups, strict=True):
            traces[(i, g)] = take_runs(trace, slice(start, start + group.batch.size))
            start += group.batch.size
    for i, groups in plans.items():
        config, results = configs[i], done[i]
        if i in failed:
            out[i] = _scalar(config, results)
            continue
        replay = _Replay([traces[(i, g)] for g in range(len(groups))])
        try:
            out[i] = run_simulate(config, **{need: results[need].payload for need in _NEEDS}, engine=replay)
        except Exception as exc:
            out[i] = exc
    return out


def _scalar(config: DesignConfig, results: dict[str, StepResult]):
    from inpipe_design.pipeline.battery_batch import scalar_step

    return scalar_step("simulate", config, results)
