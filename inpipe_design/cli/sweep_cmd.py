"""``inpipe sweep SPEC``: run a design sweep (grid and/or Monte Carlo) serially, on local cores or on Dask."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from inpipe_design.cli.common import DebugOpt, JsonOpt, SetOpt, design_file_line, err, guarded
from inpipe_design.errors import EXIT_MARGIN_FAILED, EXIT_OK, ConfigError
from inpipe_design.report.folder import overrides_hash
from inpipe_design.report.output import dumps_json
from inpipe_design.sweep.executors import EXECUTORS
from inpipe_design.sweep.outputs import write_sweep_figures
from inpipe_design.sweep.runner import SweepOutcome, run_sweep
from inpipe_design.sweep.spec import SweepPlan, load_sweep_spec
from inpipe_design.sweep.store import STORE_NAME
from inpipe_design.verify.margins import margin_column
from inpipe_design.verify.stats import margin_names, pass_rate

__all__ = ["sweep", "sweep_document"]


class _RateColumn(ProgressColumn):
    """Points per second over the recent finished chunks."""

    def render(self, task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("-- pts/s" if speed is None else f"{speed:.3g} pts/s", style="progress.data.speed")


class _Bar:
    """A rich progress bar on stderr: points done, rate, elapsed, ETA."""

    def __init__(self, title: str, enabled: bool):
        self.progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                                 _RateColumn(), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                                 console=Console(stderr=True), disable=not enabled, transient=False)
        self.title = title
        self.task = None

    def __enter__(self) -> _Bar:
        self.progress.start()
        return self

    def __call__(self, done: int, total: int) -> None:
        if self.task is None:
            # Points reused from the store are the starting point, not part of the rate.
            self.task = self.progress.add_task(self.title, total=total, completed=done)
        else:
            self.progress.update(self.task, completed=done)

    def __exit__(self, *exc) -> None:
        self.progress.stop()


def sweep_document(plan: SweepPlan, outcome: SweepOutcome, executor: str, figures: list[Path]) -> dict:
    """The ``--json`` document: counts, pass rate with its interval, per-margin failures, files."""
    frame = outcome.frame
    rate = pass_rate(frame)
    margins = []
    for name in margin_names(frame):
        ratio = frame[margin_column(name, "ratio")].astype(float)
        failed = int((~frame[margin_column(name, "passed")].fillna(True).astype(bool)).sum())
        worst = ratio.idxmin() if ratio.notna().any() else None
        margins.append({"name": name, "failed_points": failed, "evaluated_points": int(ratio.notna().sum()),
                        "min_ratio": None if worst is None else float(ratio[worst]),
                        "min_ratio_point_index": None if worst is None else int(frame.at[worst, "point_index"])})
    document = {
        "sweep": plan.name,
        "spec": plan.origin,
        "base": plan.base_origin,
        "steps": list(plan.steps),
        "executor": executor,
        "points": outcome.points,
        "evaluated_points": outcome.evaluated,
        "reused_points": outcome.reused,
        "rejected_points": outcome.rejected,
        "infeasible_points": outcome.infeasible,
        **rate.to_dict(),
        "failed_points": outcome.points - rate.passed,
        "margins": margins,
        "files": [str(p) for p in outcome.files + figures],
    }
    if plan.montecarlo is not None:
        from inpipe_design.report.robustness import robustness_summary

        document["robustness"] = robustness_summary(frame)
    return document


def _text(document: dict) -> str:
    lines = [
        f"Sweep '{document['sweep']}' ({document['spec']}): {document['points']} points, "
        f"{document['evaluated_points']} evaluated, {document['reused_points']} reused from the store"
        + (f", {document['rejected_points']} stored row(s) failed their checksum and were evaluated again"
           if document["rejected_points"] else ""),
        f"passed {document['passed_points']} / {document['points']} ({document['pass_rate']:.1%}, 95 % Wilson "
        f"interval {document['pass_rate_ci_low']:.1%} .. {document['pass_rate_ci_high']:.1%}); "
        f"infeasible {document['infeasible_points']}",
        "",
    ]
    rows = [("margin", "failed points", "min ratio", "at point")]
    for m in document["margins"]:
        rows.append((m["name"], f"{m['failed_points']} / {m['evaluated_points']}",
                     "-" if m["min_ratio"] is None else f"{m['min_ratio']:.4g}",
                     "-" if m["min_ratio_point_index"] is None else str(m["min_ratio_point_index"])))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in rows]
    lines.insert(4, "  ".join("-" * w for w in widths))
    for driver in document.get("robustness", {}).get("drivers", []):
        if driver["driver"]:
            lines.append(f"{driver['margin']}: most driven by {driver['driver']} "
                         f"(Spearman rho = {driver['spearman_rho']:+.2f})")
    return "\n".join(lines)


def sweep(
    spec: Annotated[Path, typer.Argument(help="Sweep spec YAML (see docs/sweeps.md and configs/sweeps/).",
                                         metavar="SPEC")],
    out: Annotated[Path | None, typer.Option("--out", help="Results folder. Default: reports/sweeps/<name>/.",
                                             show_default=False, metavar="DIR")] = None,
    executor: Annotated[str, typer.Option("--executor", help=f"Where points run: {', '.join(EXECUTORS)}.",
                                                    metavar="|".join(EXECUTORS))
                        ] = "serial",
    scheduler: Annotated[str | None, typer.Option("--scheduler", help="Dask scheduler address, e.g. "
                                                  "tcp://10.0.0.5:8786 (default: a LocalCluster).",
                                                  show_default=False, metavar="ADDRESS")] = None,
    workers: Annotated[int | None, typer.Option("--workers", help="Processes / LocalCluster workers. "
                                                "Default: every local core.", show_default=False, metavar="N")] = None,
    chunk_size: Annotated[int | None, typer.Option("--chunk-size", help="Points per task (default: automatic).",
                                                   show_default=False, metavar="N")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    csv: Annotated[bool, typer.Option("--csv", help="Also write results.csv (results.parquet is always written; "
                                      "the spec's `outputs: [csv]` does the same).")] = False,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Evaluate a grid and/or Monte Carlo sweep of design points; resumable, one row per point.

    Finished points are kept in DIR/points/ (Arrow chunks, each named by its checksum: an interrupted sweep keeps
    them, an edited or damaged chunk is evaluated again; a points.jsonl of earlier versions is still resumed). The
    results are DIR/results.parquet, and DIR/results.csv with --csv or the spec's `outputs: [csv]`.

    --set KEY=VALUE applies to the base design of every point (as the spec's own `set` section); without --out
    such a run writes reports/sweeps/<name>--<hash of the overrides>/.
    Exit code 0 when every point passes every margin, 1 when any point fails or is infeasible, 2 for a bad spec.
    """
    with guarded(debug):
        if executor not in EXECUTORS:
            raise ConfigError(f"--executor = {executor!r}: not one of {', '.join(EXECUTORS)}")
        if scheduler and executor != "dask":
            raise ConfigError(f"--scheduler {scheduler}: only used with --executor dask")
        if scheduler is not None:
            from inpipe_design.sweep.executors import check_scheduler_address

            check_scheduler_address(scheduler)
        if chunk_size is not None and chunk_size < 1:
            raise ConfigError(f"--chunk-size = {chunk_size}: must be >= 1")
        overrides = list(set_ or [])
        plan = load_sweep_spec(spec, overrides)
        name = plan.name if not overrides else f"{plan.name}--{overrides_hash(overrides)}"
        folder = out if out is not None else Path("reports") / "sweeps" / name
        try:
            with _Bar(f"sweep {plan.name}", enabled=not quiet and not as_json) as bar:
                outcome = run_sweep(plan, folder, executor=executor, workers=workers, scheduler=scheduler,
                                    chunk_size=chunk_size, progress=bar, csv=True if csv else None)
        except KeyboardInterrupt:
            err(f"interrupted: the finished points are kept in {folder / STORE_NAME}; "
                f"run the same command again to resume")
            raise typer.Exit(130) from None
        figures = write_sweep_figures(plan, outcome.frame, folder)
        document = sweep_document(plan, outcome, executor, figures)
        if as_json:
            sys.stdout.write(dumps_json(document) + "\n")
        else:
            print(design_file_line(plan.base_origin) + " (base of every point)")
            print(_text(document))
            err(f"wrote {len(document['files'])} files to {folder}")
        raise typer.Exit(EXIT_OK if document["failed_points"] == 0 else EXIT_MARGIN_FAILED)
