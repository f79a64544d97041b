"""Batch mode: many initial conditions / seeds of one design in one vectorized closed loop.

``monte_carlo`` draws initial tilts uniformly in +/- the given ranges (seeded) and runs them as one batch
(:func:`~inpipe_design.sim.closed_loop.simulate_batch`); ``chunk`` bounds the memory of one batch. The
metrics of every run come back as arrays, ready for a sweep's statistics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inpipe_design.sim.closed_loop import RunBatch, SimSetup, simulate_batch
from inpipe_design.sim.metrics import RunMetrics, run_metrics

__all__ = ["MonteCarloResult", "monte_carlo", "monte_carlo_draws", "run_many", "batch_metrics"]


@dataclass
class MonteCarloResult:
    phi0: np.ndarray
    psi0: np.ndarray
    metrics: list[RunMetrics]

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(m, name) for m in self.metrics])


def batch_metrics(setup: SimSetup, runs: RunBatch, trace, *, band: float, velocity_band: float,
                  friction_coefficient: float, transient_time: float = 0.0) -> list[RunMetrics]:
    """:func:`run_metrics` of every run of a batch trace."""
    out = []
    radius = np.broadcast_to(np.asarray(setup.mechanics.wheel_radius, float), (runs.size,))  # per run if stacked
    for b in range(runs.size):
        traction = np.abs(trace.torque[:, b]) / radius[b]
        out.append(run_metrics(trace.t, trace.q[:, b, 1], trace.q[:, b, 2], trace.body_rate[:, b], trace.qd[:, b, 0],
                               float(runs.velocity[b]), trace.voltage[:, b], trace.current[:, b], traction,
                               trace.normal_force[:, b], band=band, velocity_band=velocity_band,
                               friction_coefficient=friction_coefficient, lost_time=float(trace.lost_time[b]),
                               transient_time=transient_time))
    return out


def monte_carlo(setup: SimSetup, *, runs: int, phi_range: float, psi_range: float, velocity: float, duration: float,
                band: float, velocity_band: float, friction_coefficient: float, seed: int = 0,
                drag_enabled: bool = True, drag_fluctuation: float = 0.0, chunk: int = 1000,
                transient_time: float = 0.0) -> MonteCarloResult:
    """``runs`` closed-loop runs with phi0 ~ U(-phi_range, phi_range), psi0 ~ U(-psi_range, psi_range) [rad]."""
    phi0, psi0, seeds = monte_carlo_draws(runs, phi_range, psi_range, seed)
    metrics = run_many(setup, phi0, psi0, seeds, velocity=velocity, duration=duration, band=band,
                       velocity_band=velocity_band, friction_coefficient=friction_coefficient,
                       drag_enabled=drag_enabled, drag_fluctuation=drag_fluctuation, chunk=chunk,
                       transient_time=transient_time)
    return MonteCarloResult(phi0, psi0, metrics)


def monte_carlo_draws(runs: int, phi_range: float, psi_range: float, seed: int = 0):
    """(phi0, psi0, per-run seeds) of a Monte Carlo: tilts uniform in +/- the ranges [rad]."""
    rng = np.random.default_rng(seed)
    phi0 = rng.uniform(-phi_range, phi_range, runs)
    psi0 = rng.uniform(-psi_range, psi_range, runs)
    return phi0, psi0, rng.integers(0, 2**31 - 1, runs)


def run_many(setup: SimSetup, phi0, psi0, seeds, *, velocity: float, duration: float, band: float,
             velocity_band: float, friction_coefficient: float, drag_enabled: bool = True,
             drag_fluctuation: float = 0.0, chunk: int = 1000, transient_time: float = 0.0) -> list[RunMetrics]:
    """Metrics of runs with the given initial tilts and seeds, ``chunk`` runs per vectorized batch."""
    runs = len(phi0)
    metrics: list[RunMetrics] = []
    for start in range(0, runs, chunk):
        part = slice(start, min(runs, start + chunk))
        batch = RunBatch.of(phi0[part], psi0[part], velocity, duration, drag_fluctuation, seeds[part], drag_enabled)
        trace = simulate_batch(setup, batch)
        metrics += batch_metrics(setup, batch, trace, band=band, velocity_band=velocity_band,
                                 friction_coefficient=friction_coefficient, transient_time=transient_time)
    return metrics
