"""Monte Carlo of a design's closed loop over initial tilts, above the step registry.

It runs the chain up to the LQR and PID steps through the registry (``pipeline.design.run_until``) and
then integrates the runs vectorized per worker process (``sim.batch.run_many``).
"""

from __future__ import annotations

import os

import numpy as np

from inpipe_design.config.schema import DesignConfig
from inpipe_design.pipeline.design import run_until
from inpipe_design.pipeline.simulate import build_setup
from inpipe_design.sim.closed_loop import SimSetup

__all__ = ["design_setup", "monte_carlo_design"]


def design_setup(config: DesignConfig) -> SimSetup:
    """The closed loop of ``config``: the chain up to ``simulate``'s inputs, then :func:`build_setup`."""
    done = run_until(config, "simulate", include_last=False)
    return build_setup(config, drag=done["drag"].payload, dynamics=done["dynamics"].payload,
                       lqr=done["lqr"].payload, pid=done["pid"].payload, battery=done["battery"].payload)


_WORKER: dict = {}


def _worker_init(config: DesignConfig, parent_pid: int | None = None) -> None:
    if parent_pid is not None:
        from inpipe_design.pipeline.workers import end_with

        end_with(parent_pid)
    _WORKER["config"], _WORKER["setup"] = config, design_setup(config)


def _worker_runs(args):
    from inpipe_design.sim.batch import run_many

    phi0, psi0, seeds, kwargs = args
    return run_many(_WORKER["setup"], phi0, psi0, seeds, **kwargs)


def monte_carlo_design(config: DesignConfig, *, runs: int, phi_range: float, psi_range: float, velocity: float,
                       duration: float, seed: int = 0, drag_enabled: bool = True, drag_fluctuation: float = 0.0,
                       workers: int = 1):
    """Monte Carlo of the design's closed loop over initial tilts, vectorized per worker, ``workers`` processes.

    Returns a :class:`~inpipe_design.sim.batch.MonteCarloResult` (one RunMetrics per run, in draw order).
    """
    from inpipe_design.sim.batch import MonteCarloResult, monte_carlo_draws

    phi0, psi0, seeds = monte_carlo_draws(runs, phi_range, psi_range, seed)
    crit = config.criteria
    kwargs = {"velocity": velocity, "duration": duration, "band": crit.attitude_band,
              "velocity_band": crit.velocity_band, "friction_coefficient": config.pipe.friction_coefficient,
              "drag_enabled": drag_enabled, "drag_fluctuation": drag_fluctuation,
              "transient_time": crit.transient_time, "chunk": max(1, -(-runs // max(1, workers)))}
    parts = np.array_split(np.arange(runs), max(1, workers))
    jobs = [(phi0[p], psi0[p], seeds[p], kwargs) for p in parts if len(p)]
    if workers <= 1:
        _worker_init(config)
        metrics = [m for job in jobs for m in _worker_runs(job)]
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=workers, initializer=_worker_init,
                                 initargs=(config, os.getpid())) as pool:
            metrics = [m for part in pool.map(_worker_runs, jobs) for m in part]
    return MonteCarloResult(phi0, psi0, metrics)
