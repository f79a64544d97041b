"""The optimizer: SLSQP for continuous problems, differential evolution for mixed or discrete ones.

Variables are scaled to [0, 1] over their bounds; a choice is an integer index into its listed values. Every
constraint is ``ratio - 1 - FEASIBILITY_SLACK >= 0`` for each constrained margin (its safety ratio, >= 1
passes; docs/optimize.md), so the solver's optimum passes the strict ``ratio >= 1`` gate of the verify run.

Batches: SLSQP's finite-difference gradient (forward steps ``x + h e_i``, all of them) is one call of
:func:`~inpipe_design.optimize.evaluate.evaluate_candidates`; differential evolution runs with
``vectorized=True`` (``updating='deferred'``), so each generation's population is one call. Results are cached
by candidate, so the objective, the constraints and their gradients at one point cost one evaluation.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution, minimize

from inpipe_design.optimize.evaluate import CandidateRow, OptimizeContext, check_names, evaluate_candidates
from inpipe_design.optimize.spec import OptimizePlan

__all__ = ["Evaluation", "OptimizeResult", "Problem", "run_optimizer", "candidates", "violation", "FEASIBILITY_SLACK",
           "FD_STEP", "STALL_GENERATIONS"]

#: The solver asks each ratio for this much more than 1, so a point on an active constraint passes ``>= 1``.
FEASIBILITY_SLACK = 1e-4
#: Differential evolution stops after this many generations without a better candidate.
STALL_GENERATIONS = 15
#: Forward finite-difference step in the [0, 1] scaled variables.
FD_STEP = 1e-4
#: Scaled objective of a candidate whose steps failed (no objective), ~1000x the baseline.
_FAILED_OBJECTIVE = 1e3
#: Ratios above this do not bind; capping them keeps infinite ratios (zero stress) out of the solver.
_RATIO_CAP = 10.0


class _BudgetExhausted(Exception):
    pass


@dataclass
class Evaluation:
    """One row of the history: which batch and phase, the candidate's values and its evaluated row."""

    index: int
    batch: int
    phase: str
    row: CandidateRow


@dataclass
class OptimizeResult:
    """What the optimizer found: the best feasible candidate (or the closest to feasible), and the history."""

    best: CandidateRow
    feasible: bool
    baseline: CandidateRow
    history: list[Evaluation]
    constraint_names: tuple[str, ...]
    method: str
    batches: int
    message: str
    seconds: float
    phases: list[str] = field(default_factory=list)


class Problem:
    """Scaled variables <-> design overrides, a cache of evaluated candidates, objective and constraints."""

    def __init__(self, plan: OptimizePlan, context: OptimizeContext):
        self.plan = plan
        self.context = context
        self.n_continuous = len(plan.variables)
        self.n_choices = len(plan.choices)
        self.cache: dict[tuple, CandidateRow] = {}
        self.history: list[Evaluation] = []
        self.batches = 0
        self.phase = "start"
        self.constraint_names: tuple[str, ...] = ()
        self.scale = 1.0
        self.sign = 1.0 if plan.sense == "minimize" else -1.0

    # --- variables -------------------------------------------------------------------------------------------
    def overrides(self, vector: np.ndarray) -> dict[str, Any]:
        values: dict[str, Any] = {}
        for i, var in enumerate(self.plan.variables):
            u = float(np.clip(vector[i], 0.0, 1.0))
            values[var.leaf.key] = var.low + u * (var.high - var.low)
        for j, choice in enumerate(self.plan.choices):
            index = int(np.clip(round(float(vector[self.n_continuous + j])), 0, len(choice.values) - 1))
            values[choice.leaf.key] = choice.values[index]
        return values

    def scaled_start(self) -> np.ndarray:
        """The base design's values (clipped into the bounds; the middle when the base leaves a key unset)."""
        start = []
        for var in self.plan.variables:
            value = _lookup(self.plan.base_si, var.leaf.key)
            u = 0.5 if not isinstance(value, int | float) else (float(value) - var.low) / (var.high - var.low)
            start.append(float(np.clip(u, 0.0, 1.0)))
        for choice in self.plan.choices:
            value = _lookup(self.plan.base_si, choice.leaf.key)
            start.append(float(choice.values.index(value)) if value in choice.values else 0.0)
        return np.array(start, dtype=float)

    def _key(self, vector: np.ndarray) -> tuple:
        return tuple(np.round(vector[: self.n_continuous], 12)) + tuple(
            int(np.clip(round(float(v)), 0, len(c.values) - 1)) for v, c in
            zip(vector[self.n_continuous:], self.plan.choices, strict=True))

    # --- evaluation ------------------------------------------------------------------------------------------
    def evaluate(self, vectors: list[np.ndarray]) -> list[CandidateRow]:
        """Rows of ``vectors``; the ones not yet cached are evaluated together, as one batch."""
        keys = [self._key(np.asarray(v, dtype=float)) for v in vectors]
        missing: dict[tuple, np.ndarray] = {}
        for key, vector in zip(keys, vectors, strict=True):
            if key not in self.cache and key not in missing:
                missing[key] = np.asarray(vector, dtype=float)
        if missing:
            if len(self.history) + len(missing) > self.plan.max_evaluations:
                raise _BudgetExhausted
            rows = evaluate_candidates(self.context, [self.overrides(v) for v in missing.values()])
            self.batches += 1
            for key, row in zip(missing, rows, strict=True):
                self.cache[key] = row
                self.history.append(Evaluation(len(self.history), self.batches, self.phase, row))
        return [self.cache[key] for key in keys]

    def objective(self, row: CandidateRow) -> float:
        """Scaled objective to minimize (maximize is minimize of -f)."""
        if not math.isfinite(row.objective):
            return _FAILED_OBJECTIVE
        return self.sign * row.objective / self.scale

    def constraints(self, row: CandidateRow) -> np.ndarray:
        """``ratio - 1 - slack`` of every constraint (a ratio the candidate lacks counts as 0)."""
        values = []
        for name in self.constraint_names:
            ratio = row.ratios.get(name, math.nan)
            ratio = 0.0 if math.isnan(ratio) else min(ratio, _RATIO_CAP)
            values.append(ratio - 1.0 - FEASIBILITY_SLACK)
        return np.array(values, dtype=float)

    def set_up(self, rows: list[CandidateRow]) -> None:
        """Fix the constraint list (every constrained margin any first candidate reports) and the objective scale."""
        names: dict[str, None] = {}
        for row in rows:
            names.update(dict.fromkeys(row.ratios))
        self.constraint_names = tuple(names)
        finite = [abs(r.objective) for r in rows if math.isfinite(r.objective) and r.objective != 0]
        self.scale = finite[0] if finite else 1.0


def _lookup(data: dict, key: str) -> Any:
    node: Any = data
    for part in key.split("."):
        if isinstance(node, list):
            node = node[int(part)] if part.isdigit() and int(part) < len(node) else None
        elif isinstance(node, dict):
            node = node.get(part)
        else:
            return None
    return node


def _slsqp(problem: Problem, start: np.ndarray, choice_part: np.ndarray, max_iterations: int = 100) -> Any:
    """SLSQP over the continuous variables with the choices fixed at ``choice_part``."""
    def full(u: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(u, dtype=float), choice_part])

    def fun(u):
        return problem.objective(problem.evaluate([full(u)])[0])

    def con(u):
        return problem.constraints(problem.evaluate([full(u)])[0])

    memo: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def grads(u):
        key = tuple(np.round(u, 12))
        if key not in memo:
            memo[key] = _gradients_with(problem, np.asarray(u, dtype=float), choice_part)
        return memo[key]

    constraints = [{"type": "ineq", "fun": con, "jac": lambda u: grads(u)[1]}] if problem.constraint_names else []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return minimize(fun, start, jac=lambda u: grads(u)[0], method="SLSQP", bounds=[(0.0, 1.0)] * len(start),
                        constraints=constraints, options={"maxiter": max_iterations, "ftol": 1e-6})


def _gradients_with(problem: Problem, u: np.ndarray, choice_part: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward-difference gradient of the objective and Jacobian of the constraints over the continuous
    variables at ``u`` (choices fixed): ``u`` and every ``u + h e_i`` in one batch."""
    n = len(u)
    vectors = [np.concatenate([u, choice_part])]
    hs = []
    for i in range(n):
        h = FD_STEP if u[i] + FD_STEP <= 1.0 else -FD_STEP
        shifted = u.copy()
        shifted[i] += h
        vectors.append(np.concatenate([shifted, choice_part]))
        hs.append(h)
    rows = problem.evaluate(vectors)
    f0, g0 = problem.objective(rows[0]), problem.constraints(rows[0])
    grad = np.array([(problem.objective(r) - f0) / h for r, h in zip(rows[1:], hs, strict=True)])
    jac = np.column_stack([(problem.constraints(r) - g0) / h for r, h in zip(rows[1:], hs, strict=True)]) \
        if len(g0) else np.zeros((0, n))
    return grad, jac


def _differential_evolution(problem: Problem, start: np.ndarray, seed: int) -> Any:
    """Differential evolution over every variable (choices as integer indices), one batch per generation."""
    n = problem.n_continuous + problem.n_choices
    bounds = [(0.0, 1.0)] * problem.n_continuous + [(0, len(c.values) - 1) for c in problem.plan.choices]
    integrality = [False] * problem.n_continuous + [True] * problem.n_choices
    popsize = 8 if n > 1 else 15
    members = max(5, popsize * n)
    budget = problem.plan.max_evaluations - len(problem.history)
    max_generations = max(1, budget // members - 1)

    def columns(x: np.ndarray) -> list[np.ndarray]:
        x = np.asarray(x, dtype=float)
        return [x] if x.ndim == 1 else [x[:, s] for s in range(x.shape[1])]

    def objective(x):
        rows = problem.evaluate(columns(x))
        values = np.array([problem.objective(r) for r in rows])
        return values if np.asarray(x).ndim > 1 else values[0]

    def constraint(x):
        rows = problem.evaluate(columns(x))
        values = np.column_stack([problem.constraints(r) for r in rows])  # (M, S)
        return values if np.asarray(x).ndim > 1 else values[:, 0]

    constraints = (NonlinearConstraint(constraint, 0.0, np.inf),) if problem.constraint_names else ()
    stall = {"best": None, "generations": 0}

    def stalled(intermediate_result) -> bool:
        """Stop when the best candidate (feasible objective, else the smallest shortfall) has not improved for
        :data:`STALL_GENERATIONS` generations; DE's own test never fires while no member is feasible."""
        best, feasible = _best(problem)
        score = (0 if feasible else 1, problem.objective(best) if feasible else violation(best,
                                                                                          problem.constraint_names))
        previous = stall["best"]
        improved = previous is None or score[0] < previous[0] or (
            score[0] == previous[0] and score[1] < previous[1] - 1e-6 * max(1.0, abs(previous[1])))
        stall["best"], stall["generations"] = (score, 0) if improved else (previous, stall["generations"] + 1)
        return stall["generations"] >= STALL_GENERATIONS

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return differential_evolution(objective, bounds, constraints=constraints, integrality=integrality,
                                      vectorized=True, updating="deferred", polish=False, popsize=popsize,
                                      maxiter=max_generations, tol=0.01, rng=seed, x0=start,
                                      init="latinhypercube", callback=stalled)


def _best(problem: Problem, rows: list[CandidateRow] | None = None) -> tuple[CandidateRow, bool]:
    """The best feasible candidate evaluated so far, else the one closest to feasibility."""
    rows = rows if rows is not None else candidates(problem.history)
    feasible = [r for r in rows if r.feasible and all(r.ratios.get(n, 0.0) >= 1.0 for n in problem.constraint_names)]
    if feasible:
        return min(feasible, key=problem.objective), True
    return min(rows, key=lambda r: (violation(r, problem.constraint_names), problem.objective(r))), False


def candidates(history: list[Evaluation]) -> list[CandidateRow]:
    """The rows of the searched candidates: every evaluation but the base design's own (it may lie outside the
    bounds or the choices)."""
    return [e.row for e in history if e.phase != "baseline"]


def violation(row: CandidateRow, names: tuple[str, ...]) -> float:
    """Total shortfall of the ratios below 1 (a missing ratio counts as 0, an error as every constraint failed)."""
    total = 0.0
    for name in names:
        ratio = row.ratios.get(name, math.nan)
        total += 1.0 if math.isnan(ratio) else max(0.0, 1.0 - ratio)
    return total + (len(names) + 1.0 if row.error else 0.0)


def run_optimizer(plan: OptimizePlan, context: OptimizeContext) -> OptimizeResult:
    """Evaluate the baseline, then run the spec's method; the best feasible candidate of all evaluations wins."""
    started = time.perf_counter()
    problem = Problem(plan, context)
    start = problem.scaled_start()
    problem.phase = "baseline"
    baseline_row = evaluate_candidates(context, [{}])[0]  # the base design itself, as given
    problem.batches += 1
    problem.history.append(Evaluation(0, problem.batches, "baseline", baseline_row))
    problem.phase = "start"
    first = problem.evaluate([start])
    problem.set_up([baseline_row, *first])
    check_names(context, plan.origin, plan.sense, [baseline_row, *first])
    method = plan.method
    if method == "auto":
        method = "slsqp" if not plan.choices else "differential_evolution"
    phases: list[str] = []
    message = ""
    try:
        if method == "slsqp":
            problem.phase = "slsqp"
            choice_part = start[problem.n_continuous:]
            result = _slsqp(problem, start[: problem.n_continuous], choice_part) if problem.n_continuous else None
            phases.append("slsqp")
            message = f"SLSQP: {result.message}" if result is not None else "no continuous variable"
            _, found = _best(problem)
            if not found and plan.method == "auto":
                # SLSQP from the base design found no passing point: search globally, then refine.
                problem.phase = "differential_evolution"
                de = _differential_evolution(problem, start, plan.seed)
                phases.append("differential_evolution")
                message += f"; differential evolution: {de.message}"
                _polish(problem, de.x, phases)
        else:
            problem.phase = "differential_evolution"
            de = _differential_evolution(problem, start, plan.seed)
            phases.append("differential_evolution")
            message = f"differential evolution: {de.message}"
            if problem.n_continuous:
                _polish(problem, de.x, phases)
    except _BudgetExhausted:
        message += f"; stopped at max_evaluations = {plan.max_evaluations}"
    best, feasible = _best(problem)
    return OptimizeResult(best=best, feasible=feasible, baseline=baseline_row, history=problem.history,
                          constraint_names=problem.constraint_names, method=method, batches=problem.batches,
                          message=message.strip("; "), seconds=time.perf_counter() - started, phases=phases)


#: After differential evolution, SLSQP refines the best member of this many of the best choice combinations.
POLISHED_COMBINATIONS = 4
#: SLSQP iterations of one polish (the search already found the region).
POLISH_ITERATIONS = 40


def _polish(problem: Problem, x: np.ndarray, phases: list[str]) -> None:
    """SLSQP on the continuous variables from the best member of each of the best few choice combinations (the
    choices fixed): differential evolution finds the region, SLSQP the edge of the feasible set in it."""
    if not problem.n_continuous:
        return
    by_choice: dict[tuple, list[tuple]] = {}
    for key, row in problem.cache.items():
        by_choice.setdefault(tuple(key[problem.n_continuous:]), []).append((key, row))
    ranked = []
    for members in by_choice.values():
        key, row = min(members, key=lambda m: (not m[1].feasible,
                                               problem.objective(m[1]) if m[1].feasible else
                                               violation(m[1], problem.constraint_names)))
        ranked.append(((not row.feasible, problem.objective(row) if row.feasible else
                        violation(row, problem.constraint_names)), key))
    ranked.sort()
    problem.phase = "polish"
    for _, key in ranked[:POLISHED_COMBINATIONS]:
        point = np.array(key, dtype=float)
        _slsqp(problem, point[: problem.n_continuous], point[problem.n_continuous:], POLISH_ITERATIONS)
    count = min(len(ranked), POLISHED_COMBINATIONS)
    phases.append(f"polish (slsqp, {count} choice combination{'' if count == 1 else 's'})")
