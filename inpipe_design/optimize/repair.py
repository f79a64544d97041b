"""Repair an optimum that fails its verify run: a batched line search back toward the search's start point.

The search evaluates the spec's ``steps`` only (the static steps, say). Their optimum sits on the edge of what
those steps can see, and a step they leave out (the simulation's scenarios) may fail there: the softest spring
that rolls statically lets a torque step tilt the body past the band. A repair then walks the straight line in
the scaled variables from the optimum ``u*`` back to the search's start ``u0`` (the base design's values, clipped
into the bounds), with the choices kept at the optimum's:

    u(t) = u* + t (u0 - u*),   0 <= t <= 1,

and evaluates each candidate with the spec's steps **plus** the steps of the failed margins, the simulation
restricted to the scenarios that failed (so a batch costs those scenarios only, stacked across the candidates).
A candidate must pass the spec's constraints and every failed margin. The first batch is a coarse grid of ``t``
(finer near the optimum, where the objective is best); the second fills the interval between the last failing
and the first passing grid point. The smallest passing ``t`` is then run through the full verify; when that
fails on other margins, their scenarios join and the walk goes on from there (at most :data:`MAX_ROUNDS`).

The repaired point is a feasible design near the optimum, not the optimum of the larger problem: the walk
follows one line. docs/optimize.md says what it gives on the examples.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from inpipe_design.optimize.evaluate import CandidateRow, evaluate_candidates, make_context
from inpipe_design.optimize.solver import Evaluation, OptimizeResult, Problem
from inpipe_design.optimize.spec import OptimizePlan

__all__ = ["RepairRound", "RepairOutcome", "COARSE_STEPS", "FINE_POINTS", "MAX_ROUNDS", "repair_context_plan",
           "failed_scenarios", "line_candidates", "repair_round"]

#: The first batch's fractions of the way back to the start (denser near the optimum).
COARSE_STEPS = (0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0)
#: Candidates of the second batch, evenly inside the interval the first batch brackets.
FINE_POINTS = 7
#: Verify runs of one repair (the first one is the optimum's own).
MAX_ROUNDS = 3
#: Margin-name prefix of a step whose name differs from it.
_PREFIX_STEP = {"sim": "simulate"}

_log = logging.getLogger(__name__)


@dataclass
class RepairRound:
    """One walk: the margins it had to repair, the scenarios it simulated, what it found."""

    failed_margins: list[str]
    scenarios: list[str]
    steps: list[str]
    evaluations: int
    t: float | None
    candidate: CandidateRow | None


@dataclass
class RepairOutcome:
    """Every round, and the row finally chosen (``None`` when no point of the line passes)."""

    static_optimum: CandidateRow
    rounds: list[RepairRound] = field(default_factory=list)
    best: CandidateRow | None = None

    def document(self, plan: OptimizePlan) -> dict[str, Any]:
        """The ``repair`` block of the ``--json`` document (SI)."""
        return {
            "method": "line search toward the start point",
            "static_optimum": {"values_si": self.static_optimum.overrides,
                               "objective": _num(self.static_optimum.objective)},
            "rounds": [{"failed_margins": r.failed_margins, "scenarios": r.scenarios, "steps": r.steps,
                        "evaluations": r.evaluations, "t": r.t,
                        "values_si": None if r.candidate is None else r.candidate.overrides,
                        "objective": None if r.candidate is None else _num(r.candidate.objective)}
                       for r in self.rounds],
            "repaired": self.best is not None,
        }


def _num(value: float) -> float | None:
    return value if math.isfinite(value) else None


def margin_step(name: str) -> str:
    """The step a margin name belongs to (``sim.psi-kick.band_entry_time`` -> ``simulate``)."""
    prefix = name.split(".", 1)[0]
    return _PREFIX_STEP.get(prefix, prefix)


def failed_scenarios(names: list[str]) -> list[str]:
    """Scenario names of ``sim.<scenario>.<metric>`` margins, in order (a scenario name may hold dots)."""
    found: dict[str, None] = {}
    for name in names:
        if name.startswith("sim."):
            found[name[len("sim."):].rsplit(".", 1)[0]] = None
    return list(found)


def repair_context_plan(plan: OptimizePlan, failed: list[str], steps_of: dict[str, str]) -> OptimizePlan:
    """The plan a repair batch runs: the spec's steps and those of the failed margins, the scenarios cut down to
    the failed ones, and the failed margins constrained by name besides the spec's own patterns."""
    steps = list(plan.steps)
    for name in failed:
        step = steps_of.get(name) or margin_step(name)
        if step not in steps:
            steps.append(step)
    base_si = plan.base_si
    scenarios = failed_scenarios(failed)
    if scenarios and isinstance(base_si.get("scenarios"), list):
        base_si = dict(base_si)
        base_si["scenarios"] = [s for s in plan.base_si["scenarios"] if s.get("name") in scenarios]
    patterns = tuple(dict.fromkeys((*plan.margin_patterns, *failed)))
    return replace(plan, steps=tuple(steps), base_si=base_si, margin_patterns=patterns)


def line_candidates(problem: Problem, optimum: CandidateRow, ts: list[float]) -> list[dict[str, Any]]:
    """Overrides of the points ``u* + t (u0 - u*)`` (continuous variables; the optimum's choices kept)."""
    start = problem.scaled_start()[: problem.n_continuous]
    u_opt = np.array([(optimum.overrides[v.leaf.key] - v.low) / (v.high - v.low) for v in problem.plan.variables])
    choices = [float(c.values.index(optimum.overrides[c.leaf.key])) for c in problem.plan.choices]
    return [problem.overrides(np.concatenate([u_opt + t * (start - u_opt), choices])) for t in ts]


def repair_round(plan: OptimizePlan, problem: Problem, optimum: CandidateRow, failed: list[str],
                 steps_of: dict[str, str], t_low: float, *, executor: str = "serial",
                 workers: int | None = None, scheduler: str | None = None,
                 client: Any = None) -> tuple[float | None, CandidateRow | None, RepairRound]:
    """One walk from ``t_low`` (known to fail) toward the start: two batches; the smallest passing ``t``."""
    walk_plan = repair_context_plan(plan, failed, steps_of)
    context = make_context(walk_plan, executor=executor, workers=workers, scheduler=scheduler, client=client)
    evaluated: dict[float, CandidateRow] = {}

    def run(ts: list[float]) -> None:
        ts = [t for t in ts if t not in evaluated]
        if not ts:
            return
        rows = evaluate_candidates(context, line_candidates(problem, optimum, ts))
        problem.batches += 1
        for t, row in zip(ts, rows, strict=True):
            evaluated[t] = row
            problem.history.append(Evaluation(len(problem.history), problem.batches, "repair", row))

    def passes(row: CandidateRow) -> bool:
        return row.feasible and all(row.ratios.get(name, 0.0) >= 1.0 for name in failed)

    coarse = [t_low + s * (1.0 - t_low) for s in COARSE_STEPS]
    run(coarse)
    first = next((t for t in coarse if passes(evaluated[t])), None)
    if first is not None:
        below = max([t_low, *[t for t in coarse if t < first]])
        run([below + (first - below) * (k + 1) / (FINE_POINTS + 1) for k in range(FINE_POINTS)])
    passing = sorted(t for t, row in evaluated.items() if passes(row))
    t = passing[0] if passing else None
    row = evaluated[t] if t is not None else None
    _log.info("repair walk for %s: %d candidates, t = %s", ", ".join(failed), len(evaluated), t)
    return t, row, RepairRound(failed_margins=list(failed), scenarios=failed_scenarios(failed),
                               steps=list(walk_plan.steps), evaluations=len(evaluated), t=t, candidate=row)


def with_repaired(result: OptimizeResult, problem: Problem, best: CandidateRow) -> OptimizeResult:
    """The result with the repaired row as its best, the repair's evaluations in its history, and the repaired
    margins among its constraints (NaN where a candidate did not evaluate them)."""
    names = dict.fromkeys(result.constraint_names)
    for evaluation in problem.history[len(result.history):]:
        names.update(dict.fromkeys(evaluation.row.ratios))
    phases = [*result.phases, "repair"] if "repair" not in result.phases else result.phases
    return replace(result, best=best, history=list(problem.history), constraint_names=tuple(names),
                   batches=problem.batches, phases=phases)
