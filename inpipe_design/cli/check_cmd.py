"""``inpipe check``: the CI gate. Every margin of one or several design files, PASS/FAIL, JUnit XML, exit code."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Annotated

import typer

from inpipe_design.cli.common import DebugOpt, JsonOpt, SetOpt, design_file_line, err, guarded, load, margins_table
from inpipe_design.cli.design_cmd import NoCacheOpt, QuietOpt, StepLines
from inpipe_design.config import config_hash, default_config_path
from inpipe_design.errors import EXIT_BAD_INPUT, EXIT_MARGIN_FAILED, EXIT_OK, InpipeError
from inpipe_design.pipeline.cache import StepCache
from inpipe_design.report.output import dumps_json
from inpipe_design.verify.junit import SuiteResult, write_junit

__all__ = ["check"]

EXIT_INTERNAL = 3

ConfigsArg = Annotated[
    list[Path] | None,
    typer.Argument(help="Design YAML files. Default: the bundled paper design (inside the installed package; "
                        "`inpipe config init` writes an editable copy).", show_default=False),
]
JunitOpt = Annotated[
    Path | None,
    typer.Option("--junit", help="Write JUnit XML here: one test suite per design file, one test case per margin.",
                 show_default=False),
]


def _evaluate(path: Path | None, overrides: list[str], cache: StepCache | None, quiet: bool
              ) -> tuple[SuiteResult, dict, int]:
    """One design file -> its suite, its JSON entry and its exit code (0, 1, 2 or 3)."""
    from inpipe_design.pipeline.run import run_design  # the chain loads when it runs (cli/main.py)

    origin = str(path) if path is not None else str(default_config_path())
    started = time.perf_counter()
    try:
        cfg = load(path, overrides)
        run = run_design(cfg, overrides=overrides, cache=cache, draw_figures=False,
                         progress=None if quiet else StepLines())
    except InpipeError as exc:
        suite = SuiteResult(name=Path(origin).stem, origin=origin, error=str(exc))
        return suite, {"design": None, "origin": origin, "passed": False, "error": str(exc), "margins": []}, \
            exc.exit_code
    except Exception as exc:  # noqa: BLE001 - a bug: still report the other files, exit 3 at the end
        message = f"internal error: {type(exc).__name__}: {exc}"
        suite = SuiteResult(name=Path(origin).stem, origin=origin, error=message)
        return suite, {"design": None, "origin": origin, "passed": False, "error": message, "margins": []}, \
            EXIT_INTERNAL
    steps = run.margin_step()
    suite = SuiteResult(name=cfg.name, origin=origin, margins=run.margins, margin_steps=steps,
                        seconds=time.perf_counter() - started)
    entry = {
        "design": cfg.name,
        "origin": origin,
        "config_hash": config_hash(cfg),
        "passed": run.passed,
        "error": None,
        "failed_margins": [m.name for m in run.failed_margins],
        "margins": [{"step": steps[m.name], **m.to_dict()} for m in run.margins],
        "cache_hits": {name: record.cache_hit for name, record in run.records.items()},
    }
    return suite, entry, EXIT_OK if run.passed else EXIT_MARGIN_FAILED


def check(configs: ConfigsArg = None, set_: SetOpt = None, junit: JunitOpt = None, as_json: JsonOpt = False,
          quiet: QuietOpt = False, no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """Check the margins of design files (no PDF): PASS/FAIL table, optional JUnit XML.

    Exit code 0 when every margin of every file passes, 1 when a margin fails, 2 when a file is bad
    input (the worst over all files; the other files are still checked).
    """
    with guarded(debug):
        if junit is not None:  # before any design is checked: an unwritable path fails at once
            from inpipe_design.config.files import check_output_file

            check_output_file(junit, "--junit")
        paths: list[Path | None] = list(configs) if configs else [None]
        cache = None if no_cache else StepCache()
        suites, entries, codes = [], [], []
        for path in paths:
            suite, entry, code = _evaluate(path, list(set_ or []), cache, quiet or as_json)
            suites.append(suite)
            entries.append(entry)
            codes.append(code)
        if junit is not None:
            write_junit(suites, junit)
        worst = max(codes)
        failed = [f"{s.name}:{m.name}" for s in suites for m in s.margins if not m.passed]
        if as_json:
            document = {"passed": worst == EXIT_OK, "exit_code": worst, "designs": entries,
                        "failed_margins": failed, "junit": str(junit) if junit else None}
            sys.stdout.write(dumps_json(document) + "\n")
        else:
            for suite in suites:
                print(design_file_line(suite.origin))
                if suite.error:
                    print(f"{suite.origin}: ERROR")
                    named = suite.origin in suite.error  # loader messages already start with the file
                    err(f"error: {suite.error}" if named else f"error: {suite.origin}: {suite.error}")
                    continue
                verdict = "PASS" if all(m.passed for m in suite.margins) else "FAIL"
                print(f"{suite.name} ({suite.origin}): {verdict}")
                print(margins_table(suite.margins))
                print()
            margins_total = sum(len(s.margins) for s in suites)
            print(f"check: {len(suites)} design file(s), {margins_total} margins, {len(failed)} failed"
                  + (f", {sum(1 for s in suites if s.error)} not evaluated" if any(s.error for s in suites) else ""))
            if junit is not None:
                print(f"junit: {junit}")
            if failed:
                err(f"FAIL: {', '.join(failed)}")
        raise typer.Exit(worst if worst in (EXIT_OK, EXIT_MARGIN_FAILED, EXIT_BAD_INPUT) else EXIT_INTERNAL)
