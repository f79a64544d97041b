"""``inpipe design``: every step of the chain, one report folder (PDF, PNG, CSV, JSON, resolved config)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from inpipe_design.cli.common import (
    ConfigArg,
    DebugOpt,
    JsonOpt,
    NoCacheOpt,
    SetOpt,
    design_file_line,
    err,
    guarded,
    load,
    margins_table,
)
from inpipe_design.errors import EXIT_MARGIN_FAILED, EXIT_OK

__all__ = ["design", "StepLines", "SimulationBar", "simulation_progress", "QuietOpt", "NoCacheOpt"]

QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress lines, only the verdict.")]
DesignOutOpt = Annotated[
    Path | None,
    typer.Option("--out", help="Report folder (replaced as a whole). Default: reports/<design name>/; with --set, "
                 "reports/<design name>--<hash of the overrides>/ (a what-if run never replaces the baseline).",
                 show_default=False),
]


class StepLines:
    """Progress as one line per step on stderr (``[2/5] dynamics  computed  3.1 s``)."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.live = bool(getattr(self.stream, "isatty", lambda: False)())

    def start(self, name: str, index: int, total: int) -> None:
        if self.live:  # on a terminal, show the running step right away and finish the line later
            self.stream.write(f"[{index + 1}/{total}] {name} ...")
            self.stream.flush()

    def finish(self, name: str, index: int, total: int, *, cached: bool, seconds: float) -> None:
        how = "cached" if cached else "computed"
        line_start = "\r" if self.live else ""
        self.stream.write(f"{line_start}[{index + 1}/{total}] {name:<12} {how:<8} {seconds:6.2f} s\n")
        self.stream.flush()


class SimulationBar:
    """A transient rich progress bar on stderr: simulated seconds of the running batch of scenarios."""

    def __init__(self, console: Console | None = None):
        self.console = console or Console(stderr=True)
        self.progress: Progress | None = None
        self.task = None

    def begin(self, label: str, total: float) -> None:
        if self.console.is_terminal:
            self.console.file.write("\r\033[K")  # the step line "[8/8] simulate ..." gives way to the bar
        short = label if len(label) <= 48 else label[:45] + "..."
        self.progress = Progress(TextColumn(f"  simulate {short}"), BarColumn(),
                                 TextColumn("{task.completed:.2f} / {task.total:.3g} s simulated"),
                                 TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                                 console=self.console, transient=True)
        self.progress.start()
        self.task = self.progress.add_task(label, total=total)

    def advance(self, done: float) -> None:
        if self.progress is not None:
            self.progress.update(self.task, completed=done)

    def end(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None


def simulation_progress(*, quiet: bool, as_json: bool, stdout=None) -> SimulationBar | None:
    """The simulation's progress bar, or None: quiet, JSON, or stdout not a terminal (piped, CI, a test runner)."""
    stdout = stdout or sys.stdout
    if quiet or as_json or not bool(getattr(stdout, "isatty", lambda: False)()):
        return None
    return SimulationBar()


def design(config: ConfigArg = None, set_: SetOpt = None, out: DesignOutOpt = None, as_json: JsonOpt = False,
           quiet: QuietOpt = False, no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """Run the whole design chain and write one checked report folder: report.pdf, figures, results.json, CSV.

    Exit code 0 when every margin passes, 1 when one fails (the report is still written and names it),
    2 for bad input. A what-if run (--set without --out) writes reports/<name>--<hash of the overrides>/ and
    leaves the baseline folder reports/<name>/ as it is.
    """
    with guarded(debug):
        # The chain, the report and their scipy / sympy / matplotlib load here, not at start-up (cli/main.py).
        from inpipe_design.pipeline.cache import StepCache
        from inpipe_design.pipeline.run import run_design
        from inpipe_design.report.folder import (
            REPORT_PDF,
            check_report_target,
            default_report_dir,
            design_document,
            write_report_folder,
        )
        from inpipe_design.report.output import dumps_json
        from inpipe_design.sim import progress as sim_progress

        cfg = load(config, set_)
        overrides = list(set_ or [])
        folder = out if out is not None else default_report_dir(cfg, overrides)
        check_report_target(folder)  # an unwritable or foreign folder fails now, not after the whole design
        if not as_json and not quiet:
            print(design_file_line(cfg))
        if out is None and overrides and not quiet and not as_json:
            err(f"what-if run (--set without --out): writing {folder}/; the baseline {default_report_dir(cfg)}/ "
                f"is left as it is")
        with sim_progress.reporting(simulation_progress(quiet=quiet, as_json=as_json)):
            run = run_design(cfg, overrides=overrides, cache=None if no_cache else StepCache(),
                             progress=None if quiet else StepLines())
        files = write_report_folder(run, folder)
        failed = [m.name for m in run.failed_margins]
        verdict = "PASS" if run.passed else "FAIL"
        if as_json:
            sys.stdout.write(dumps_json({**design_document(run, files), "report_dir": str(folder)}) + "\n")
        elif quiet:
            print(f"{cfg.name}: {verdict} -> {folder / REPORT_PDF}")
        else:
            passed_count = len(run.margins) - len(failed)
            print(f"Design '{cfg.name}': {verdict} ({passed_count} of {len(run.margins)} margins pass, "
                  f"{len(run.results)} steps, config {run.config_hash})")
            print()
            print(margins_table(run.margins))
            print()
            print(f"report: {folder}/ ({len(files)} files: {', '.join(files)})")
        if failed:
            if not as_json:
                err(f"FAIL: {len(failed)} margin(s) failed: {', '.join(failed)}")
            raise typer.Exit(EXIT_MARGIN_FAILED)
        raise typer.Exit(EXIT_OK)
