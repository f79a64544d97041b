"""Run an optimization end to end: search, write the folder, verify the optimum, write its design report."""

from __future__ import annotations

import datetime as dt
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from inpipe_design.errors import ConfigError
from inpipe_design.optimize.diagnose import binding_constraints, infeasibility_report
from inpipe_design.optimize.evaluate import close_workers, make_context
from inpipe_design.optimize.outputs import (
    CLOSEST_YAML,
    HISTORY_NAME,
    OPTIMIZED_YAML,
    comparison_rows,
    comparison_text,
    design_yaml,
    history_frame,
    write_comparison_pdf,
    write_convergence,
)
from inpipe_design.optimize.repair import MAX_ROUNDS, RepairOutcome, repair_round, with_repaired
from inpipe_design.optimize.solver import OptimizeResult, Problem, run_optimizer
from inpipe_design.optimize.spec import OptimizePlan

if TYPE_CHECKING:
    from inpipe_design.pipeline.run import DesignRun

__all__ = ["OptimizeOutcome", "run_optimize", "check_results_folder", "REPORT_SUBDIR", "COMPARISON_NAME",
           "OPTIMIZE_MARKER"]

REPORT_SUBDIR = "report"
COMPARISON_NAME = "comparison"


@dataclass
class OptimizeOutcome:
    """The finished run: the optimizer's result, the verify verdict and the files written."""

    plan: OptimizePlan
    result: OptimizeResult
    verify_passed: bool | None
    verify_failed: list[str]
    files: list[Path] = field(default_factory=list)
    explanation: list[str] = field(default_factory=list)
    comparison: list[dict] = field(default_factory=list)
    #: The walk back toward the start when the optimum failed its verify run (``None``: no repair ran).
    repair: RepairOutcome | None = None
    #: The steps the verify run ran, in order (``verify: design``: the whole chain of ``inpipe design``, the region
    #: map included when ``region.in_design``); empty when no verify run ran.
    verify_steps: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return self.result.feasible and self.verify_passed is not False


def _dask_client(executor: str, workers: int | None, scheduler: str | None) -> tuple[Any, Any]:
    if executor != "dask":
        return None, None
    from inpipe_design.sweep.executors import _dask_client as connect

    return connect(workers, scheduler)


#: Written into every results folder: a later run replaces only a folder that holds it (or a new or empty one).
OPTIMIZE_MARKER = ".inpipe-optimize"


def check_results_folder(out: Path) -> None:
    """Before any search: ``out`` is new, empty or an earlier results folder (it is replaced as a whole), and it can
    be written. ConfigError (exit 2) otherwise, so a run never ends on a folder it may not touch."""
    from inpipe_design.config.files import check_output_folder

    out = Path(out)
    check_output_folder(out, "--out", replaced=True)
    if not out.is_dir():
        return
    here = Path.cwd().resolve()
    if out.resolve() == here or out.resolve() in here.parents:
        raise ConfigError(f"--out {out}: is the folder you are in (or one above it); it would be replaced as a "
                          "whole: give a new folder, e.g. --out reports/optimize/mine")
    if any(out.iterdir()) and not (out / OPTIMIZE_MARKER).is_file():
        raise ConfigError(f"--out {out}: the folder exists and is not an inpipe optimize folder (no "
                          f"{OPTIMIZE_MARKER} marker); it would be replaced as a whole, so give a new or empty folder")


def run_optimize(plan: OptimizePlan, out: Path, *, executor: str = "serial", workers: int | None = None,
                 scheduler: str | None = None, today: str | None = None) -> OptimizeOutcome:
    """Optimize, then (when a passing point was found) write optimized.yaml, verify it and write its report.

    The folder is built next to ``out`` and swapped in whole when complete (``report.output.swapped_folder``): a
    run killed during the verify run leaves the previous run's folder, never a new optimum beside old results.
    """
    from inpipe_design.report.output import swapped_folder

    out = Path(out)
    check_results_folder(out)
    client, cluster = _dask_client(executor, workers, scheduler)
    context = make_context(plan, executor=executor, workers=workers, scheduler=scheduler, client=client)
    try:
        result = run_optimizer(plan, context)
    finally:
        close_workers(context)
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    date = today or dt.date.today().isoformat()
    try:
        with swapped_folder(out) as building:
            outcome = _write_results(plan, result, building, out, date, executor=executor, workers=workers,
                                     scheduler=scheduler)
            (building / OPTIMIZE_MARKER).write_text("inpipe-design optimize results: a later run replaces only "
                                                    "folders that hold this file\n", encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot write the results folder ({exc.strerror or exc})") from None
    return outcome


def _write_results(plan: OptimizePlan, result: OptimizeResult, building: Path, out: Path, date: str,
                   **executor: Any) -> OptimizeOutcome:
    """Every file of the run into ``building``; the paths returned name them as they will be, under ``out``."""
    files: list[Path] = []
    explanation: list[str] = []
    verify_passed: bool | None = None
    verify_failed: list[str] = []
    verify_steps: list[str] = []
    repair: RepairOutcome | None = None
    if result.feasible:
        path = building / OPTIMIZED_YAML
        path.write_text(design_yaml(plan, result.best, result.baseline, date=date), encoding="utf-8")
        files.append(out / OPTIMIZED_YAML)
        if plan.verify is not None:
            origin = out / OPTIMIZED_YAML
            run = _verify(path, plan.verify, origin)
            if not run.passed and plan.repair == "line_search" and plan.variables:
                result, repair, run = _repair(plan, result, run, path, date, origin, **executor)
            from inpipe_design.report.folder import write_report_folder

            # the report of the design file as written (one report, however many verify runs the repair needed)
            files += [out / REPORT_SUBDIR / name for name in write_report_folder(run, building / REPORT_SUBDIR)]
            verify_passed, verify_failed = run.passed, [m.name for m in run.failed_margins]
            # 'design' names the whole chain: say which steps that was (the region map too, by default); a list
            # of steps is reported as the spec gives it
            verify_steps = list(run.results) if _is_whole_design(plan.verify) else list(plan.verify)
    else:
        path = building / CLOSEST_YAML
        path.write_text(design_yaml(plan, result.best, result.baseline, date=date, optimum=False), encoding="utf-8")
        files.append(out / CLOSEST_YAML)
        explanation = infeasibility_report(plan, result)

    frame = history_frame(plan, result)
    frame.to_parquet(building / f"{HISTORY_NAME}.parquet", index=False)
    frame.to_csv(building / f"{HISTORY_NAME}.csv", index=False)
    files += [out / f"{HISTORY_NAME}.parquet", out / f"{HISTORY_NAME}.csv"]
    write_convergence(plan, result, frame, building / "convergence.png")
    files.append(out / "convergence.png")

    rows = comparison_rows(plan, result)
    found = "optimum" if result.feasible else "closest"
    text = comparison_text(rows, found)
    (building / f"{COMPARISON_NAME}.txt").write_text(text + "\n", encoding="utf-8")
    from inpipe_design.report.output import dumps_json

    (building / f"{COMPARISON_NAME}.json").write_text(dumps_json(rows) + "\n", encoding="utf-8")
    subtitle = (f"spec {plan.origin}, base {plan.base_origin}, {plan.sense} {plan.objective}, method {result.method}, "
                f"{len(result.history)} evaluations in {result.batches} batches, {date}")
    write_comparison_pdf(rows, building / f"{COMPARISON_NAME}.pdf", title=f"inpipe optimize {plan.name}: baseline vs "
                         + ("optimum" if result.feasible else "closest candidate"), subtitle=subtitle, found=found)
    files += [out / f"{COMPARISON_NAME}.{ext}" for ext in ("txt", "json", "pdf")]
    files.append(out / OPTIMIZE_MARKER)
    return OptimizeOutcome(plan=plan, result=result, verify_passed=verify_passed, verify_failed=verify_failed,
                           files=files, explanation=explanation, comparison=rows, repair=repair,
                           verify_steps=verify_steps)


def _repair(plan: OptimizePlan, result: OptimizeResult, run: DesignRun, path: Path, date: str, origin: Path,
            **executor: Any) -> tuple[OptimizeResult, RepairOutcome, DesignRun]:
    """Walk back toward the start point until the verify run passes (optimize/repair.py), at most
    :data:`~inpipe_design.optimize.repair.MAX_ROUNDS` walks; the walks' failed margins accumulate. Returns the
    result with the repaired best row, the repair's record and the verify run of the design file as written."""
    problem = Problem(plan, None)
    problem.history, problem.batches = list(result.history), result.batches
    outcome = RepairOutcome(static_optimum=result.best)
    failed = [m.name for m in run.failed_margins]
    steps_of = run.margin_step()
    t_low = 0.0
    client, cluster = _dask_client(executor.get("executor", "serial"), executor.get("workers"),
                                   executor.get("scheduler"))
    try:
        for _ in range(MAX_ROUNDS):
            t, row, walk = repair_round(plan, problem, result.best, failed, steps_of, t_low, client=client,
                                        **executor)
            outcome.rounds.append(walk)
            if row is None:
                break
            outcome.best = row
            path.write_text(design_yaml(plan, row, result.baseline, date=date, repaired=True), encoding="utf-8")
            run = _verify(path, plan.verify, origin)
            if run.passed:
                break
            steps_of.update(run.margin_step())
            failed += [m.name for m in run.failed_margins if m.name not in failed]
            t_low = t
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    if outcome.best is None:
        # no point of the line passes: the static optimum stays, as written first, with its failed verify run
        return with_repaired(result, problem, result.best), outcome, run
    return with_repaired(result, problem, outcome.best), outcome, run


def _is_whole_design(steps: tuple[str, ...]) -> bool:
    from inpipe_design.pipeline.design import STEP_ORDER

    return set(steps) == set(STEP_ORDER)


def _verify(path: Path, steps: tuple[str, ...], origin: Path) -> DesignRun:
    """Run the optimum's design file through the verify steps (the full design for 'design'); ``origin`` is where
    the file will be once the folder is swapped in (the report names it)."""
    from inpipe_design.config.loader import config_from_raw, load_raw
    from inpipe_design.pipeline.cache import StepCache
    from inpipe_design.pipeline.run import run_design

    raw, lines = load_raw(path)
    config = config_from_raw(raw, origin=str(origin), lines=lines)
    logging.getLogger(__name__).info("verify run of %s", path)
    return run_design(config, cache=StepCache(), steps=None if _is_whole_design(steps) else steps)


def outcome_document(outcome: OptimizeOutcome, executor: str) -> dict:
    """The ``--json`` document (SI; ratios >= 1 pass)."""
    plan, result = outcome.plan, outcome.result
    best = result.best
    return {
        "optimize": plan.name,
        "spec": plan.origin,
        "base": plan.base_origin,
        "steps": list(plan.steps),
        "method": result.method,
        "phases": result.phases,
        "solver_message": result.message,
        "executor": executor,
        "seed": plan.seed,
        "evaluations": len(result.history),
        "batches": result.batches,
        "optimizer_seconds": result.seconds,
        "objective": {"path": plan.objective, "sense": plan.sense, "baseline": _num(result.baseline.objective),
                      "optimum": _num(best.objective)},
        "feasible": result.feasible,
        "optimum" if result.feasible else "closest": {"values_si": best.overrides, "ratios": best.ratios},
        "constraints": list(result.constraint_names),
        "binding_constraints": binding_constraints(result) if not result.feasible else [],
        "explanation": outcome.explanation,
        "verify": None if plan.verify is None else {"steps": outcome.verify_steps or list(plan.verify),
                                                   "passed": outcome.verify_passed,
                                                   "failed_margins": outcome.verify_failed},
        "repair": None if outcome.repair is None else outcome.repair.document(plan),
        "comparison": outcome.comparison,
        "passed": outcome.passed,
        "files": [str(p) for p in outcome.files],
    }


def _num(value: float) -> float | None:
    import math

    return value if math.isfinite(value) else None
