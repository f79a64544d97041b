"""Evaluate a batch of candidate designs: the one place where the optimizer meets the step evaluators.

:func:`evaluate_candidates` takes the whole batch (a population, or a point and its finite-difference
neighbours) and returns one :class:`CandidateRow` per candidate. It runs today through the sweep's point
evaluation (``sweep.evaluate.evaluate_chunk``, spread by ``sweep.executors.run_chunks``); swapping in a
vectorized step evaluator changes this function only.
"""

from __future__ import annotations

import fnmatch
import math
import os
from dataclasses import dataclass, field
from typing import Any

from inpipe_design.optimize.spec import MIN_MARGIN_RATIO, OptimizePlan, OutputBound
from inpipe_design.sweep.evaluate import SweepContext
from inpipe_design.sweep.executors import chunked, local_workers, run_chunks
from inpipe_design.sweep.points import SweepPoint
from inpipe_design.verify.margins import margin_column, margin_name_of_column

__all__ = ["OptimizeContext", "CandidateRow", "make_context", "evaluate_candidates", "bound_name", "check_names",
           "close_workers"]


@dataclass
class OptimizeContext:
    """What a batch needs: the sweep context of the base design, objective, constraints and the executor."""

    sweep: SweepContext
    objective: str
    margin_patterns: tuple[str, ...]
    output_bounds: tuple[OutputBound, ...]
    executor: str = "serial"
    workers: int | None = None
    scheduler: str | None = None
    #: A Dask client kept for the whole run (a LocalCluster per batch would cost seconds each).
    client: Any = None
    evaluations: int = 0
    pool: Any = field(default=None, repr=False)
    shared: Any = field(default=None, repr=False)


@dataclass
class CandidateRow:
    """One evaluated candidate: objective, every constraint ratio (>= 1 passes), feasibility and error."""

    overrides: dict[str, Any]
    objective: float
    ratios: dict[str, float]
    feasible: bool
    error: str = ""
    outputs: dict[str, Any] = field(default_factory=dict)


def bound_name(bound: OutputBound, side: str) -> str:
    """Name of an output-bound constraint, e.g. ``spring.spring_design.outer_coil_diameter_m <= max``."""
    return f"{bound.output} {'>= min' if side == 'min' else '<= max'}"


def make_context(plan: OptimizePlan, *, executor: str = "serial", workers: int | None = None,
                 scheduler: str | None = None, client: Any = None) -> OptimizeContext:
    outputs = [b.output for b in plan.output_bounds]
    if plan.objective != MIN_MARGIN_RATIO:
        outputs.append(plan.objective)
    sweep = SweepContext(base_si=plan.base_si, base_origin=plan.base_origin, steps=plan.steps, inputs=plan.leaves,
                         record_outputs=tuple(outputs), record_margins=None)
    return OptimizeContext(sweep=sweep, objective=plan.objective, margin_patterns=plan.margin_patterns,
                           output_bounds=plan.output_bounds, executor=executor, workers=workers,
                           scheduler=scheduler, client=client)


def _wanted(name: str, patterns: tuple[str, ...]) -> bool:
    return any(fnmatch.fnmatchcase(name, p) for p in patterns)


def _min_ratio(number: float, low: float) -> float:
    """A ratio >= 1 exactly when ``number >= low``: number / low for a positive bound, else the margin above the
    bound over its size (a bound of 0 or below: number / low would flip the sense)."""
    ratio = number / low if low > 0 else 1.0 + (number - low) / (abs(low) or 1.0)
    return _on_side(ratio, number >= low)


def _max_ratio(number: float, high: float) -> float:
    """A ratio >= 1 exactly when ``number <= high``: high / number where both are positive, else the margin below
    the bound over its size."""
    ratio = high / number if high > 0 and number > 0 else 1.0 + (high - number) / (abs(high) or 1.0)
    return _on_side(ratio, number <= high)


def _on_side(ratio: float, holds: bool) -> float:
    """The ratio, kept on the side of 1 the comparison itself is on (rounding must not pass a bound missed by an
    ulp, nor fail one met exactly)."""
    if math.isnan(ratio):
        return ratio
    return max(ratio, 1.0) if holds else min(ratio, math.nextafter(1.0, 0.0))


def _to_candidate(context: OptimizeContext, overrides: dict[str, Any], row: dict[str, Any]) -> CandidateRow:
    ratios: dict[str, float] = {}
    for column, value in row.items():
        name = margin_name_of_column(column)
        if name is not None and _wanted(name, context.margin_patterns):
            number = float(value) if value is not None else math.nan
            if not math.isfinite(number):  # the sweep stores an infinite ratio (zero stress) as NaN
                number = math.inf if row.get(margin_column(name, "passed")) else math.nan
            ratios[name] = number
    outputs = {k[len("output."):]: v for k, v in row.items() if k.startswith("output.")}
    for bound in context.output_bounds:
        value = outputs.get(bound.output)
        number = float(value) if isinstance(value, int | float) and not isinstance(value, bool) else math.nan
        if bound.low is not None:
            ratios[bound_name(bound, "min")] = _min_ratio(number, bound.low)
        if bound.high is not None:
            ratios[bound_name(bound, "max")] = _max_ratio(number, bound.high)
    error = str(row.get("error") or "")
    if context.objective == MIN_MARGIN_RATIO:
        finite = [r for r in ratios.values() if math.isfinite(r)]
        objective = min(finite) if finite and not error else math.nan
    else:
        value = outputs.get(context.objective)
        objective = float(value) if isinstance(value, int | float) and not isinstance(value, bool) else math.nan
    # no ratio at all: a named constraint matched nothing (infeasible), unless the spec constrains nothing
    constrained = bool(context.margin_patterns or context.output_bounds)
    feasible = (not error and math.isfinite(objective) and (bool(ratios) or not constrained)
                and all(r >= 1.0 for r in ratios.values()))
    return CandidateRow(overrides=overrides, objective=objective, ratios=ratios, feasible=feasible, error=error,
                        outputs=outputs)


def _run(context: OptimizeContext, chunks: list[list[SweepPoint]]):
    """The chunks' rows. One run has many small batches, so the workers outlive a batch: a process pool (or the
    Dask client with the context scattered once) is kept in the context until :func:`close_workers`."""
    if context.executor == "processes":
        from inpipe_design.sweep import executors

        if context.pool is None:
            from concurrent.futures import ProcessPoolExecutor

            context.pool = ProcessPoolExecutor(max_workers=local_workers(context.workers),
                                               mp_context=executors._start_forkserver(),
                                               initializer=executors._init_worker,
                                               initargs=(context.sweep, executors._inpipe_environment(),
                                                         os.getpid()))
        return list(context.pool.map(executors._evaluate_in_worker, chunks))
    if context.executor == "dask" and context.client is not None:
        from inpipe_design.sweep.evaluate import evaluate_chunk

        if context.shared is None:
            context.shared = context.client.scatter(context.sweep, broadcast=True, hash=False)
        futures = context.client.map(evaluate_chunk, [context.shared] * len(chunks), chunks, pure=False)
        return context.client.gather(futures)
    return run_chunks(context.sweep, chunks, context.executor, workers=context.workers,
                      scheduler=context.scheduler, client=context.client)


def close_workers(context: OptimizeContext) -> None:
    """Shut down the process pool of a run (the Dask client belongs to its caller)."""
    if context.pool is not None:
        context.pool.shutdown(wait=True, cancel_futures=True)
        context.pool = None
    context.shared = None


def evaluate_candidates(context: OptimizeContext, candidates: list[dict[str, Any]]) -> list[CandidateRow]:
    """Rows of a batch of candidates (``config key -> SI value`` overrides of the base design), in order.

    The batch goes to the executor in one go (``serial``: one chunk; ``processes`` / ``dask``: one chunk per
    worker); one failing candidate becomes a row with its ``error``, never an exception.
    """
    if not candidates:
        return []
    start = context.evaluations
    points = [SweepPoint(index=start + i, point_id=f"candidate-{start + i}", inputs=dict(c))
              for i, c in enumerate(candidates)]
    context.evaluations += len(points)
    if context.executor == "serial":
        chunks = [points]
    else:
        workers = context.workers or (local_workers(None) if context.scheduler is None else 4)
        chunks = chunked(points, max(1, math.ceil(len(points) / workers)))
    rows: dict[int, dict[str, Any]] = {}
    for chunk_rows in _run(context, chunks):
        for row in chunk_rows:
            rows[int(row["point_index"])] = row
    return [_to_candidate(context, dict(c), rows[start + i]) for i, c in enumerate(candidates)]


def _suggestion(name: str, names: list[str]) -> str:
    import difflib

    close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
    if not close:  # every word of the given name in one output: 'spring.peak_force' -> 'spring.peak_spring_force_N'
        words = [w for w in name.replace(".", "_").split("_") if w]
        close = [n for n in names if all(w in n for w in words)][:1]
    return f" (did you mean '{close[0]}'?)" if close else ""


def check_names(context: OptimizeContext, origin: str, sense: str, rows: list[CandidateRow]) -> None:
    """A spec whose objective, output bounds or margin patterns match nothing is a bad spec (exit 2).

    Said after the first evaluations: the outputs and margins of a step are known once it ran. ``rows`` are the
    first candidates; those whose steps failed say nothing about names and are skipped.
    """
    from inpipe_design.errors import ConfigError

    good = [r for r in rows if not r.error]
    if not good:
        return
    outputs = good[0].outputs
    wanted = [("objective." + sense, context.objective)] if context.objective != MIN_MARGIN_RATIO else []
    wanted += [(f"constraints (output {b.output})", b.output) for b in context.output_bounds]
    for label, name in wanted:
        value = outputs.get(name)
        if isinstance(value, int | float) and not isinstance(value, bool):
            continue
        every = _all_outputs(context)
        raise ConfigError(f"{origin}: {label} = {name!r}: not a numeric output of the steps "
                          f"{', '.join(context.sweep.steps)}{_suggestion(name, every)}; outputs are <step>.<key> "
                          f"paths into a step's JSON (inpipe <step> --json)")
    names = set().union(*(r.ratios for r in good))
    for pattern in context.margin_patterns:
        if not any(fnmatch.fnmatchcase(n, pattern) for n in names):
            margins = sorted(n for n in names if " " not in n)
            raise ConfigError(f"{origin}: constraints: {pattern!r} matches no margin of the steps "
                              f"{', '.join(context.sweep.steps)}{_suggestion(pattern, margins)}; margins: "
                              f"{', '.join(margins)}")


def _all_outputs(context: OptimizeContext) -> list[str]:
    """Every numeric output name of the base design's steps (one evaluation that records them all)."""
    from dataclasses import replace

    from inpipe_design.sweep.evaluate import evaluate_chunk

    sweep = replace(context.sweep, record_outputs=None)
    row = evaluate_chunk(sweep, [SweepPoint(index=-1, point_id="names", inputs={})])[0]
    return sorted(k[len("output."):] for k, v in row.items() if k.startswith("output.")
                  and isinstance(v, int | float) and not isinstance(v, bool))
