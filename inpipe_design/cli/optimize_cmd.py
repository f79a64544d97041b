"""``inpipe optimize SPEC``: the best design that passes every margin (SLSQP / differential evolution)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from inpipe_design.cli.common import DebugOpt, JsonOpt, SetOpt, err, guarded
from inpipe_design.errors import EXIT_MARGIN_FAILED, EXIT_OK, ConfigError

__all__ = ["optimize"]

_EXECUTORS = ("serial", "processes", "dask")


def _text(document: dict, comparison: str) -> str:
    objective = document["objective"]
    lines = [f"Optimize '{document['optimize']}' ({document['spec']}): {objective['sense']} {objective['path']}, "
             f"method {document['method']} ({', '.join(document['phases']) or '-'}), {document['evaluations']} "
             f"evaluations in {document['batches']} batches, {document['optimizer_seconds']:.1f} s"]
    if document["feasible"]:
        lines.append(f"optimum: {objective['path']} = {objective['optimum']:.6g} (base design "
                     + (f"{objective['baseline']:.6g})" if objective["baseline"] is not None else "-)"))
    else:
        lines.append("no candidate passes every constraint; the closest one:")
    repair = document.get("repair")
    if repair is not None:
        static = repair["static_optimum"]["objective"]
        lines.append(f"the static optimum ({objective['path']} = "
                     + (f"{static:.6g}" if static is not None else "-") + ") failed its verify run: "
                     + ", ".join(repair["rounds"][0]["failed_margins"]))
        for walk in repair["rounds"]:
            lines.append(f"  repair: {walk['evaluations']} candidates toward the start point with "
                         f"{', '.join(walk['steps'])} (scenarios {', '.join(walk['scenarios']) or '-'}): "
                         + (f"passes at t = {walk['t']:.4g}" if walk["t"] is not None else "no candidate passes"))
    lines += ["", comparison, ""]
    verify = document["verify"]
    if document["feasible"] and verify is not None:
        lines.append(f"verify ({', '.join(verify['steps'])}): " + ("PASS" if verify["passed"] else
                                                                     "FAIL: " + ", ".join(verify["failed_margins"])))
    for line in document["explanation"]:
        lines.append(line)
    return "\n".join(lines)


def optimize(
    spec: Annotated[Path, typer.Argument(help="Optimization spec YAML (see docs/optimize.md, configs/optimize/).",
                                         metavar="SPEC")],
    out: Annotated[Path | None, typer.Option("--out", help="Results folder. Default: reports/optimize/<name>/.",
                                             show_default=False, metavar="DIR")] = None,
    executor: Annotated[str, typer.Option("--executor", help="Where the batches run: serial, processes, dask.",
                                          metavar="serial|processes|dask")] = "serial",
    scheduler: Annotated[str | None, typer.Option("--scheduler", help="Dask scheduler address (default: a "
                                                  "LocalCluster).", show_default=False, metavar="ADDRESS")] = None,
    workers: Annotated[int | None, typer.Option("--workers", help="Processes / LocalCluster workers. Default: "
                                                "every local core.", show_default=False, metavar="N")] = None,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Find the best design that passes every margin: optimized.yaml, history, convergence plot, comparison
    table and the optimum's design report.

    Exit code 0 when a passing optimum is found and passes the verify run, 1 when no candidate passes (the
    binding constraints are named) or the verify run fails, 2 for a bad spec.
    """
    with guarded(debug):
        if executor not in _EXECUTORS:
            raise ConfigError(f"--executor = {executor!r}: not one of {', '.join(_EXECUTORS)}")
        if scheduler and executor != "dask":
            raise ConfigError(f"--scheduler {scheduler}: only used with --executor dask")
        if scheduler is not None:
            from inpipe_design.sweep.executors import check_scheduler_address

            check_scheduler_address(scheduler)
        from inpipe_design.optimize.outputs import comparison_text
        from inpipe_design.optimize.runner import outcome_document, run_optimize
        from inpipe_design.optimize.spec import load_optimize_spec
        from inpipe_design.report.output import dumps_json

        plan = load_optimize_spec(spec, list(set_ or []))
        folder = out if out is not None else Path("reports") / "optimize" / plan.name
        outcome = run_optimize(plan, folder, executor=executor, workers=workers, scheduler=scheduler)
        document = outcome_document(outcome, executor)
        if as_json:
            sys.stdout.write(dumps_json(document) + "\n")
        else:
            found = "optimum" if outcome.result.feasible else "closest"
            print(_text(document, comparison_text(outcome.comparison, found)))
            err(f"wrote {len(outcome.files)} files to {folder}")
        raise typer.Exit(EXIT_OK if outcome.passed else EXIT_MARGIN_FAILED)
