"""Sweep points: the grid (product or zip) times the Monte Carlo draws, each with a stable hash.

Draws are made here, in the parent, from the spec's seed, so every executor evaluates exactly the
same points. A Monte Carlo spec on top of a grid reuses the same draws at every grid point (common
random numbers: differences between grid points are not sampling noise).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from inpipe_design.pipeline.cache import code_fingerprint
from inpipe_design.sweep.spec import MonteCarloPlan, SweepPlan, VaryPlan

__all__ = ["SweepPoint", "expand_points", "draw_samples", "point_id", "sweep_fingerprint", "inverse_cdf"]


@dataclass(frozen=True)
class SweepPoint:
    """One design to evaluate: ``inputs`` maps config key paths to resolved (SI) values."""

    index: int
    point_id: str
    inputs: dict[str, Any]
    grid_index: int = -1
    sample: int = -1


def sweep_fingerprint(plan: SweepPlan) -> str:
    """Hash of everything but the varied values: base design, steps, what is recorded and the toolkit's code
    (a store written by other code is not reused: its rows may differ)."""
    text = json.dumps({"base": plan.base_si, "steps": list(plan.steps), "outputs": plan.record_outputs,
                       "margins": plan.record_margins, "code": code_fingerprint()}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def point_id(fingerprint: str, inputs: dict[str, Any]) -> str:
    """Stable hash of one point: same base, steps and inputs -> same id, run after run (float repr is exact)."""
    text = json.dumps({"sweep": fingerprint, "inputs": inputs}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def inverse_cdf(vary: VaryPlan, u: np.ndarray) -> np.ndarray:
    """Map uniform numbers u in (0, 1) to the distribution of ``vary`` (SI)."""
    p = vary.params
    if vary.distribution == "uniform":
        return p["low"] + (p["high"] - p["low"]) * u
    from scipy.special import ndtri  # on first use (Monte Carlo draws only)

    z = ndtri(u)
    if vary.distribution == "normal":
        return p["mean"] + p["std"] * z
    return p["median"] * np.exp(p["sigma"] * z)


def draw_samples(mc: MonteCarloPlan) -> np.ndarray:
    """``samples x inputs`` array of SI draws: plain random or Latin hypercube, from the seed."""
    rng = np.random.default_rng(mc.seed)
    dims = len(mc.vary)
    if mc.method == "latin_hypercube":
        from scipy.stats import qmc  # on first use: scipy.stats is about 0.3 s of start-up

        u = qmc.LatinHypercube(d=dims, rng=rng).random(mc.samples)
    else:
        u = rng.random((mc.samples, dims))
    # u == 0 would map to -inf for normal draws; random() can return exactly 0.
    u = np.clip(u, np.finfo(float).tiny, 1.0 - np.finfo(float).eps)
    return np.column_stack([inverse_cdf(v, u[:, j]) for j, v in enumerate(mc.vary)])


def _grid_rows(plan: SweepPlan) -> list[dict[str, Any]]:
    if not plan.grid:
        return [{}]
    keys = [axis.leaf.key for axis in plan.grid]
    columns = [axis.values for axis in plan.grid]
    combos = zip(*columns, strict=True) if plan.combine == "zip" else itertools.product(*columns)
    return [dict(zip(keys, combo, strict=True)) for combo in combos]


def _plain(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def expand_points(plan: SweepPlan) -> list[SweepPoint]:
    """Every point of the sweep, in a fixed order (grid outer, samples inner)."""
    fingerprint = sweep_fingerprint(plan)
    grid_rows = _grid_rows(plan)
    has_grid = bool(plan.grid)
    if plan.montecarlo is not None:
        draws = draw_samples(plan.montecarlo)
        mc_keys = [v.leaf.key for v in plan.montecarlo.vary]
        samples = [dict(zip(mc_keys, map(float, row), strict=True)) for row in draws]
    else:
        samples = [None]
    points = []
    for g, grid_inputs in enumerate(grid_rows):
        for s, sample_inputs in enumerate(samples):
            inputs = {k: _plain(v) for k, v in grid_inputs.items()}
            if sample_inputs is not None:
                inputs.update(sample_inputs)
            points.append(SweepPoint(
                index=len(points), point_id=point_id(fingerprint, inputs), inputs=inputs,
                grid_index=g if has_grid else -1, sample=s if sample_inputs is not None else -1,
            ))
    return points
