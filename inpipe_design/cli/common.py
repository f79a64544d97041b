"""Options every subcommand shares, error handling and output rendering. No physics here."""

from __future__ import annotations

import os
import sys
import traceback
from collections.abc import Callable, Iterable
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from inpipe_design.config import DesignConfig, default_config_path, load_config
from inpipe_design.errors import EXIT_BAD_INPUT, EXIT_MARGIN_FAILED, EXIT_OK, ConfigError, InpipeError

if TYPE_CHECKING:  # the results, the margins and their writers load with the command that makes them
    from inpipe_design.pipeline.result import StepResult
    from inpipe_design.verify.margins import Margin

__all__ = [
    "ConfigArg",
    "SetOpt",
    "JsonOpt",
    "OutOpt",
    "DebugOpt",
    "NoCacheOpt",
    "run_chain",
    "guarded",
    "load",
    "emit",
    "margins_table",
    "err",
    "design_file_line",
    "is_bundled",
    "BUNDLED_DESIGN",
]

EXIT_INTERNAL = 3

BUNDLED_DESIGN = "the bundled paper design"
ConfigArg = Annotated[
    Path | None,
    typer.Argument(help=f"Design YAML file. Default: {BUNDLED_DESIGN} (inside the installed package; "
                        "`inpipe config init` writes an editable copy).", show_default=False),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", help="Override a config key, with units: --set robot.mass='2.2 kg'. Repeatable.",
                 show_default=False, metavar="KEY=VALUE"),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON document (SI units) on stdout.")]
OutOpt = Annotated[
    Path | None,
    typer.Option("--out", help="Write JSON, CSV tables and PNG figures into this folder.", show_default=False,
                 metavar="DIR"),
]
DebugOpt = Annotated[bool, typer.Option("--debug", help="Show the Python traceback of an error.")]
NoCacheOpt = Annotated[bool, typer.Option("--no-cache", help="Recompute every step; do not read or write the "
                                                            "step cache (INPIPE_CACHE_DIR).")]


def err(message: str) -> None:
    """A line on stderr."""
    print(message, file=sys.stderr)


def _debug_wanted(debug: bool) -> bool:
    return debug or os.environ.get("INPIPE_DEBUG", "") not in ("", "0")


@contextmanager
def guarded(debug: bool = False):
    """Turn user errors into one line on stderr and exit code 2 (or the error's own code)."""
    try:
        yield
    except typer.Exit:
        raise
    except InpipeError as exc:
        if _debug_wanted(debug):
            traceback.print_exc()
        err(f"error: {exc}")
        raise typer.Exit(exc.exit_code) from None
    except KeyboardInterrupt:
        err("interrupted")
        raise typer.Exit(130) from None
    except BrokenPipeError:
        # The reader went away (`inpipe ... | head`): not an error of ours; silence the final flush.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        raise typer.Exit(EXIT_OK) from None
    except Exception as exc:  # a bug, not the user's input: say so, keep it short
        if _debug_wanted(debug):
            traceback.print_exc()
        else:
            err(f"internal error: {type(exc).__name__}: {exc} (run with --debug for the traceback)")
        raise typer.Exit(EXIT_INTERNAL) from None


def load(config_path: Path | None, overrides: list[str] | None, *, out: Path | None = None) -> DesignConfig:
    """The design file with its overrides; ``out`` (a command's ``--out DIR``) is checked first, before any
    computing (a path that cannot be written fails in a second, not after the run)."""
    if out is not None:
        from inpipe_design.config.files import check_output_folder
        from inpipe_design.report.output import check_output_target

        check_output_folder(out, "--out", replaced=False)
        check_output_target(out)
    return load_config(config_path, overrides or [])


def run_chain(config: DesignConfig, last: str, *, include_last: bool = True, no_cache: bool = False,
              figures: Iterable[str] = ()) -> dict[str, StepResult]:
    """The chain up to step ``last`` through the step cache ``inpipe design`` shares (none with ``--no-cache``).

    ``figures``: the steps whose figures the command writes (``--out``); they come with them.
    """
    from inpipe_design.pipeline.cache import StepCache
    from inpipe_design.pipeline.run import run_until_cached

    return run_until_cached(config, last, include_last=include_last, cache=None if no_cache else StepCache(),
                            figures=figures)


def is_bundled(origin: str | Path) -> bool:
    """Whether ``origin`` is the design file bundled with the toolkit (the default design)."""
    try:
        return Path(origin).resolve() == default_config_path().resolve()
    except (OSError, InpipeError):
        return False


def design_file_line(origin: str | Path | DesignConfig) -> str:
    """``design file: /path/paper.yaml (bundled paper design)``: the first line of every command's text output."""
    path = origin.origin if isinstance(origin, DesignConfig) else str(origin)
    return f"design file: {path}" + (" (bundled paper design)" if is_bundled(path) else "")


def margins_table(margins: Iterable[Margin]) -> str:
    """A fixed-width PASS/FAIL table of margins: the failing ones first, each followed by its cause when known."""
    margins = list(margins)
    ordered = [m for m in margins if not m.passed] + [m for m in margins if m.passed]
    rows = [("margin", "value", "limit", "unit", "ratio", "result")]
    for m in ordered:
        sign = ">=" if m.kind == "min" else "<="
        rows.append((m.name, f"{m.value:.5g}", f"{sign} {m.limit:.5g}", m.unit, f"{m.ratio:.3g}",
                     "PASS" if m.passed else "FAIL"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(rows[0], widths, strict=True)).rstrip(),
             "  ".join("-" * w for w in widths)]
    for margin, row in zip(ordered, rows[1:], strict=True):
        lines.append("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip())
        if not margin.passed and margin.cause:
            lines.append(f"  cause: {margin.cause}")
    return "\n".join(lines)


def emit(results: list[StepResult], *, document: dict[str, Any], as_json: bool, out: Path | None,
         json_name: str, text: Callable[[], str], config: DesignConfig | None = None) -> None:
    """Render results (JSON or text), write files to ``out``, and exit 0 or 1 by the margins.

    The text output starts with the design file ``config`` was read from (not the JSON: it has ``origin``).
    """
    from inpipe_design.report.output import dumps_json, write_step_files

    margins = [m for r in results for m in r.margins]
    if out is not None:
        try:
            written = write_step_files(out, results, document, json_name)
        except OSError as exc:  # not a folder we can write: the user's --out, not a bug
            raise ConfigError(f"--out {out}: cannot write the output folder ({exc.strerror or exc})") from None
        if not as_json:
            err(f"wrote {len(written)} files to {out}")
    if as_json:
        sys.stdout.write(dumps_json(document) + "\n")
    else:
        if config is not None:
            print(design_file_line(config))
        print(text())
        if margins:
            print()
            print(margins_table(margins))
    failed = [m.name for m in margins if not m.passed]
    if failed:
        if not as_json:
            err(f"FAIL: {len(failed)} margin(s) failed: {', '.join(failed)}")
        raise typer.Exit(EXIT_MARGIN_FAILED)
    raise typer.Exit(EXIT_OK)


# Re-exported for commands that need the code without importing errors.
BAD_INPUT = EXIT_BAD_INPUT
