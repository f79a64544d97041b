"""The report folder of a design run: ``results.json``, CSV tables, figures, the resolved design and the PDF.

Written atomically (``report.output.swapped_folder``): the folder is built next to its target and swapped in
only when complete, so a killed run leaves the previous report intact.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import yaml

from inpipe_design.config.loader import parse_override
from inpipe_design.config.resolved import resolved_config_yaml, resolved_rows
from inpipe_design.config.schema import DesignConfig
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.run import DesignRun
from inpipe_design.report.output import dumps_json, swapped_folder
from inpipe_design.version import __version__

__all__ = [
    "design_document",
    "write_report_folder",
    "default_report_dir",
    "check_report_target",
    "overrides_hash",
    "REPORT_PDF",
    "REPORT_MARKER",
    "RESULTS_JSON",
    "RESOLVED_YAML",
    "OVERRIDES_YAML",
]

#: Written into every report folder: the writer replaces only folders that carry it (or are new or empty).
REPORT_MARKER = ".inpipe-report"
REPORT_PDF = "report.pdf"
RESULTS_JSON = "results.json"
RESOLVED_YAML = "config.resolved.yaml"
OVERRIDES_YAML = "overrides.yaml"


def overrides_hash(overrides: Iterable[str]) -> str:
    """A short hash of ``--set`` overrides: the same overrides in any order (last value of a key wins) hash alike."""
    mapping = _overrides_mapping(list(overrides))
    text = json.dumps(sorted(mapping.items()), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def default_report_dir(config: DesignConfig, overrides: Iterable[str] | None = None) -> Path:
    """``reports/<design name>/`` under the working directory; with overrides ``reports/<name>--<hash>/``.

    A what-if run (``--set`` without ``--out``) thus gets a folder of its own and never replaces the baseline.
    """
    overrides = list(overrides or [])
    if not overrides:
        return Path("reports") / config.name
    return Path("reports") / f"{config.name}--{overrides_hash(overrides)}"


def _overrides_mapping(overrides: list[str]) -> dict[str, Any]:
    return {key: value for key, value in (parse_override(text) for text in overrides)}


def design_document(run: DesignRun, files: list[str] | None = None) -> dict[str, Any]:
    """``results.json``: every step's results (SI) and all margins, plus how each step was obtained."""
    config = run.config
    by_step = run.margin_step()
    margins = [{"step": by_step[m.name], **m.to_dict()} for m in run.margins]
    document: dict[str, Any] = {
        "design": config.name,
        "description": config.description,
        "origin": config.origin,
        "toolkit_version": __version__,
        "config_hash": run.config_hash,
        "created_utc": run.created_utc,
        "passed": run.passed,
        "failed_margins": [m.name for m in run.failed_margins],
        "margins": margins,
        "step_order": list(run.results),
        "pipeline": [run.records[name].to_dict() for name in run.results],
        "results": {name: result.to_json() for name, result in run.results.items()},
        "steps": [{"step": name, **step.to_dict()} for name, result in run.results.items() for step in result.steps],
        "overrides": _overrides_mapping(run.overrides),
        "inputs": [{"key": row.key, "value": row.value, "unit": row.unit, "source": row.source,
                    "category": row.category} for row in resolved_rows(config)],
    }
    if files is not None:
        document["files"] = files
    return document


def _output_names(run: DesignRun) -> tuple[dict[tuple[str, str], str], dict[tuple[str, str], str]]:
    """File names of tables and figures; a name two steps share gets the step name as prefix."""
    used = {REPORT_PDF, RESULTS_JSON, RESOLVED_YAML, OVERRIDES_YAML}
    tables, figures = {}, {}
    for kind, target in (("tables", tables), ("figures", figures)):
        for step, result in run.results.items():
            names = result.tables if kind == "tables" else run.figures_png.get(step, {})
            for name in names:
                chosen = name if name not in used else f"{step}_{name}"
                used.add(chosen)
                target[(step, name)] = chosen
    return tables, figures


def check_report_target(out: Path) -> None:
    """Everything the report writer checks of ``out``, before any computing: a new, empty or earlier report
    folder, in a folder that can be written."""
    from inpipe_design.config.files import check_output_folder

    check_output_folder(Path(out), "--out", replaced=True)
    _check_replaceable(Path(out))


def _check_replaceable(out: Path) -> None:
    """The folder is replaced as a whole: refuse anything but a new, empty or earlier report folder.

    An earlier report carries :data:`REPORT_MARKER` (reports of versions before the marker: a ``results.json``
    with this toolkit's ``config_hash`` and ``toolkit_version``). The working directory and its parents are
    never replaced.
    """
    if not out.exists():
        return
    if not out.is_dir():
        raise ConfigError(f"--out {out}: is a file, not a folder; give a new or report folder")
    here = Path.cwd().resolve()
    if out.resolve() == here or out.resolve() in here.parents:
        raise ConfigError(f"--out {out}: is the folder you are in (or one above it); it would be replaced as a "
                          "whole: give a new folder, e.g. --out reports/what-if")
    if not any(out.iterdir()):
        return
    if (out / REPORT_MARKER).is_file():
        return
    try:
        earlier = json.loads((out / RESULTS_JSON).read_text(encoding="utf-8"))
        if isinstance(earlier, dict) and "config_hash" in earlier and "toolkit_version" in earlier:
            return
    except (OSError, ValueError):
        pass
    raise ConfigError(f"--out {out}: the folder exists and is not an inpipe report (no {REPORT_MARKER} marker); "
                      "it would be replaced as a whole, so give a new or empty folder")


def write_report_folder(run: DesignRun, out: Path, *, pdf: bool = True,
                        before_swap: Callable[[Path], None] | None = None) -> list[str]:
    """Write the run's folder atomically: built next to ``out``, swapped in only when complete.

    Returns the file names written. ``before_swap`` is called with the finished staging folder (tests use it).
    """
    from inpipe_design.report.pdf import write_report_pdf

    _check_replaceable(Path(out))
    table_names, figure_names = _output_names(run)
    try:
        with swapped_folder(Path(out)) as folder:
            files: list[str] = []
            for (step, name), file_name in table_names.items():
                run.results[step].tables[name].to_csv(folder / file_name, index=False)
                files.append(file_name)
            for (step, name), file_name in figure_names.items():
                (folder / file_name).write_bytes(run.figures_png[step][name])
                files.append(file_name)
            (folder / RESOLVED_YAML).write_text(resolved_config_yaml(run.config), encoding="utf-8")
            overrides_text = (f"# --set overrides of this run ({len(run.overrides)}), as given on the command line\n"
                              + (yaml.safe_dump(_overrides_mapping(run.overrides), sort_keys=False, allow_unicode=True)
                                 if run.overrides else "{}\n"))
            (folder / OVERRIDES_YAML).write_text(overrides_text, encoding="utf-8")
            files += [RESOLVED_YAML, OVERRIDES_YAML]
            if pdf:
                write_report_pdf(run, folder / REPORT_PDF, figure_files=figure_names)
                files.append(REPORT_PDF)
            (folder / REPORT_MARKER).write_text(f"inpipe-design {__version__} report folder: the report writer "
                                                "replaces only folders that hold this file\n", encoding="utf-8")
            files += [REPORT_MARKER, RESULTS_JSON]
            (folder / RESULTS_JSON).write_text(dumps_json(design_document(run, sorted(files))) + "\n", encoding="utf-8")
            if before_swap is not None:
                before_swap(folder)
    except OSError as exc:  # the --out folder cannot be written (read-only, /proc, no space): bad input
        raise ConfigError(f"--out {out}: cannot write the report folder ({exc.strerror or exc})") from None
    return sorted(files)
