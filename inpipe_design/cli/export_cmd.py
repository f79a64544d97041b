"""``inpipe export``: the design's controller as a C99 header, a MATLAB .mat file or JSON (report/export.py)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from inpipe_design.cli.common import ConfigArg, DebugOpt, JsonOpt, SetOpt, design_file_line, err, guarded, load
from inpipe_design.errors import EXIT_MARGIN_FAILED, EXIT_OK, ConfigError
from inpipe_design.pipeline.cache import StepCache
from inpipe_design.pipeline.run import run_design
from inpipe_design.report.export import EXPORT_STEPS, export_content, export_document, format_of, write_export
from inpipe_design.report.output import dumps_json

__all__ = ["export"]

FormatOpt = Annotated[
    str | None,
    typer.Option("--format", help="c-header (C99, for the firmware), mat (MATLAB, scipy.io.savemat) or json. "
                 "Default: from the --out suffix (.h, .mat, .json).", show_default=False,
                 metavar="c-header|mat|json"),
]
ExportOutOpt = Annotated[
    Path | None,
    typer.Option("--out", help="File to write. Required unless --json prints the export document.",
                 show_default=False, metavar="FILE"),
]


def _check_export_target(out: Path, config: Path | None) -> None:
    """The export file: writable, and never the design file it is made from (it would be replaced)."""
    from inpipe_design.config import default_config_path
    from inpipe_design.config.files import check_output_file

    check_output_file(out, "--out")
    source = config if config is not None else default_config_path()
    try:
        same = out.exists() and source.exists() and os.path.samefile(out, source)
    except OSError:
        same = False
    if same:
        raise ConfigError(f"--out {out}: is the design file this export is made from; it would be replaced "
                          "(give another file, e.g. --out inpipe_controller.h)")


def export(config: ConfigArg = None, set_: SetOpt = None, fmt: FormatOpt = None, out: ExportOutOpt = None,
           as_json: JsonOpt = False, debug: DebugOpt = False) -> None:
    """Export the controller: LQR K, A2/B2/C2 and their ZOH discretization, PID gains, sample time, encoder,
    Mahony and voltage constants, for the firmware (C header), MATLAB (.mat) or any tool (JSON).

    Exit code 0, or 1 when a margin of the exported steps fails (the file is still written), 2 for bad input.
    """
    with guarded(debug):
        if out is None and not as_json:
            raise ConfigError("--out FILE: give the file to write (e.g. --out inpipe_controller.h), or --json to "
                              "print the export document")
        chosen = format_of(out, fmt) if out is not None or fmt is not None else "json"
        if out is not None:
            _check_export_target(out, config)
        cfg = load(config, set_)
        run = run_design(cfg, overrides=list(set_ or []), cache=StepCache(), draw_figures=False,
                         steps=list(EXPORT_STEPS))
        if any(run.results[name].payload is None for name in EXPORT_STEPS):  # a cache entry without its payload
            run = run_design(cfg, overrides=list(set_ or []), cache=None, draw_figures=False,
                             steps=list(EXPORT_STEPS))
        content = export_content(cfg, run.results, created_utc=run.created_utc)
        if out is not None:
            write_export(content, chosen, out)
        failed = [m.name for m in run.failed_margins]
        if as_json:
            sys.stdout.write(dumps_json(export_document(content)) + "\n")
        else:
            print(design_file_line(cfg))
            print(f"wrote {out} ({chosen}): {len(content.variables)} quantities of '{cfg.name}' "
                  f"(LQR K 3x4, PID gains, Ts = {content['Ts'].value:g} s), config {content.config_hash}")
        if failed:
            err(f"FAIL: the exported design fails {len(failed)} margin(s): {', '.join(failed)}")
            raise typer.Exit(EXIT_MARGIN_FAILED)
        raise typer.Exit(EXIT_OK)
