"""The design report as one PDF (matplotlib ``PdfPages``, no LaTeX).

Pages, in order: cover (design, overall PASS/FAIL, toolkit version, config hash, date, overrides,
steps); the margin table; per step its results and calculation sheet (formula with the paper's
equation, substituted values with units, result); every figure of every step (one landscape page
each); the resolved inputs with their sources. Text uses DejaVu Sans and DejaVu Sans Mono (shipped with
matplotlib), embedded as TrueType subsets, so it looks the same on every reader and stays searchable and
extractable. Figures are drawn again from the Figure the step returned (kept pickled next to the PNG, also in the
step cache) as vector graphics; a figure without one is embedded as its PNG.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib
from matplotlib.figure import Figure
from matplotlib.image import BboxImage, imread
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.transforms import Bbox, TransformedBbox

from inpipe_design.plots.output import figure_from_bytes
from inpipe_design.report.output import to_jsonable
from inpipe_design.report.pages import PageList, write_pages
from inpipe_design.report.sheet import A4_LANDSCAPE, PDF_FONTS, Column, SheetWriter, core_font_text
from inpipe_design.version import __version__

if TYPE_CHECKING:
    from inpipe_design.pipeline.run import DesignRun

__all__ = ["write_report_pdf", "MARGINS_HEADING", "INPUTS_HEADING", "SHEET_HEADING", "FIGURE_HEADING"]

MARGINS_HEADING = "Design margins"
SHEET_HEADING = "Calculation sheet: {step}"
FIGURE_HEADING = "Figure {number}: {step} / {name}"
INPUTS_HEADING = "Resolved inputs and their sources"

_PASS_COLOR, _FAIL_COLOR = "#1a7f37", "#cf222e"


def _verdict(passed: bool) -> tuple[str, str]:
    return ("PASS", _PASS_COLOR) if passed else ("FAIL", _FAIL_COLOR)


def _number(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    if math.isnan(value):
        return "n/a"
    return f"{value:.5g}" if math.isfinite(value) else str(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _matrix_rows(value: Any) -> list[list[str]] | None:
    """A small vector or matrix of numbers (e.g. A2, B2, K, eigenvalues as [re, im]) as text cells, else None."""
    if not isinstance(value, list) or not value or len(value) > 12:
        return None
    if all(_number_or_none(v) for v in value):
        return [[_number(v) for v in value]]
    if all(isinstance(row, list) and row and len(row) <= 12 and all(_number_or_none(v) for v in row) for row in value):
        return [[_number(v) for v in row] for row in value]
    return None


def _records(value: Any, limit: int = 30) -> list[dict[str, Any]] | None:
    """A short list of records (scenarios, iterations) flattened to scalar fields, else None.

    Nested mappings one level down (``metrics``, ``disturbance``) are flattened (a clashing key as
    ``disturbance.duration_s``); lists inside a record (its margins,
    traces) are left out: margins are in the margin table, series in the CSV files.
    """
    if not isinstance(value, list) or not value or len(value) > limit or not all(isinstance(v, dict) for v in value):
        return None
    flat_records = []
    for record in value:
        flat: dict[str, Any] = {}
        for key, item in record.items():
            if isinstance(item, dict):  # a key that clashes with one of the record's own is named by its mapping
                flat.update({k if k not in record and k not in flat else f"{key}.{k}": v for k, v in item.items()
                             if _number_or_none(v) or isinstance(v, str | bool)})
            elif _number_or_none(item) or isinstance(item, str | bool):
                flat[key] = item
        flat_records.append(flat)
    return flat_records if any(flat_records) else None


def _records_table(sheet: SheetWriter, records: list[dict[str, Any]]) -> None:
    """Records (scenarios, iterations) as a table with one column per record and one row per field.

    A record's ``name`` (or its number) heads its column; the fields are the rows, so twenty metrics of seven
    scenarios fit a portrait page. More records than fit side by side continue in a further table; text fields too
    long for a column (a scenario's source) follow the table, one line per record.
    """
    titles = [str(record.get("name") or number) for number, record in enumerate(records, 1)]
    fields: list[str] = []
    for record in records:
        fields += [k for k in record if k != "name" and k not in fields]
    cells = {k: [_number(record[k]) if k in record else "" for record in records] for k in fields}
    field_width = min(max([8, *(len(k) for k in fields)]), 40)
    room = max(10, min(30, (sheet.width_chars - field_width) // len(records) - 2))  # a column's width, at most
    short = [k for k in fields if not any(len(c) > room for c in cells[k])]
    texts = [k for k in fields if k not in short]
    field_width = min(max([8, *(len(k) for k in short)]), 40)
    width = min(max([6, *(len(t) for t in titles), *(len(c) for k in short for c in cells[k])]), room)
    per_table = max(1, (sheet.width_chars - field_width) // (width + 2))
    for start in range(0, len(records), per_table):
        chunk = slice(start, start + per_table)
        columns = [Column("quantity", field_width)] + [Column(t, width, "right") for t in titles[chunk]]
        sheet.table(columns, [[k, *cells[k][chunk]] for k in short])
        sheet.gap(0.4)
    for k in texts:
        sheet.paragraph(f"{k}:", weight="bold", keep_with_next=1)
        for title, text in zip(titles, cells[k], strict=True):
            if text:
                sheet.paragraph(f"{title}: {text}", indent=2, color="0.25")
        sheet.gap(0.4)


def _number_or_none(value: Any) -> bool:
    return value is None or _is_number(value)


def _cover(sheet: SheetWriter, run: DesignRun) -> None:
    config = run.config
    verdict, color = _verdict(run.passed)
    sheet.new_page(f"Design report: {config.name}")
    if config.description:
        sheet.paragraph(config.description, size=10)
    sheet.gap(1.5)
    sheet.paragraph(f"Overall: {verdict}", size=26, weight="bold", color=color, family="sans-serif")
    failed = run.failed_margins
    passed_count = len(run.margins) - len(failed)
    sheet.paragraph(f"{passed_count} of {len(run.margins)} margins pass", size=10)
    for margin in failed:
        unit = "" if margin.unit == "1" else f" {margin.unit}"
        sheet.paragraph(f"FAIL {margin.name}: value {margin.value:.5g}{unit}, limit "
                        f"{'>=' if margin.kind == 'min' else '<='} {margin.limit:.5g}{unit}",
                        color=_FAIL_COLOR, weight="bold")
        if margin.cause:
            sheet.paragraph(f"cause: {margin.cause}", indent=5, color=_FAIL_COLOR)
    sheet.gap(1.5)
    facts = [
        ("design", config.name),
        ("design file", config.origin),
        ("config hash", run.config_hash),
        ("toolkit", f"inpipe-design {__version__}"),
        ("date (UTC)", run.created_utc),
        ("overrides", "; ".join(run.overrides) if run.overrides else "none"),
    ]
    sheet.table([Column("", 12), Column("", 90)], [[k, v] for k, v in facts], header_row=False)
    sheet.gap(1.5)
    rows, colors = [], []
    for name, result in run.results.items():
        record = run.records[name]
        verdict_text, verdict_color = _verdict(result.passed)
        rows.append([name, verdict_text if result.margins else "-", str(len(result.margins)), str(len(result.steps)),
                     "cache" if record.cache_hit else "computed", record.description])
        colors.append([None, verdict_color if result.margins else None, None, None, None, None])
    sheet.table([Column("step", 12), Column("result", 6), Column("margins", 7), Column("calc steps", 10),
                 Column("obtained", 8), Column("what", 50)], rows, colors)


def _margins(sheet: SheetWriter, run: DesignRun) -> None:
    sheet.new_page(MARGINS_HEADING)
    sheet.paragraph("ratio = value / limit for a minimum, limit / value for a maximum; a margin passes at ratio >= 1. "
                    "Under each margin: where its limit comes from.")
    sheet.gap()
    rows, colors, details = [], [], []
    for margin in run.margins:
        verdict, color = _verdict(margin.passed)
        sign = ">=" if margin.kind == "min" else "<="
        ratio = margin.ratio
        rows.append([margin.name, f"{margin.value:.5g}", f"{sign} {margin.limit:.5g}", margin.unit,
                     f"{ratio:.3g}" if math.isfinite(ratio) else "inf", verdict])
        colors.append([None, None, None, None, None, color])
        details.append(margin.source + (f"; {margin.description}" if margin.description else "")
                       + (f"; cause: {margin.cause}" if margin.cause else ""))
    if not rows:
        sheet.paragraph("No step reported a margin.")
        return
    name_width = min(max(20, *(len(m.name) for m in run.margins)), 56)  # names stay on one line
    sheet.table([Column("margin", name_width), Column("value", 11, "right"), Column("limit", 14, "right"),
                 Column("unit", 7), Column("ratio", 6, "right"), Column("pass", 4)], rows, colors, details=details)


def _calculation_sheet(sheet: SheetWriter, run: DesignRun) -> None:
    for name, result in run.results.items():
        sheet.new_page(SHEET_HEADING.format(step=name))
        record = run.records[name]
        if record.description:
            sheet.paragraph(record.description, weight="bold")
        sheet.paragraph(f"cache key {record.cache_key} ({'from the step cache' if record.cache_hit else 'computed'});"
                        f" upstream: {', '.join(record.needs) or 'none'}", color="0.35")
        sheet.gap()
        # numpy arrays and scalars -> plain lists and numbers; an infinite margin stays inf (not None)
        summary = to_jsonable(result.summary, keep_nonfinite=True)
        scalars = [[key, _number(value)] for key, value in summary.items()
                   if isinstance(value, str | int | float | bool) or value is None]
        if scalars:
            sheet.paragraph("Results (SI units, unit in the key name)", weight="bold", keep_with_next=3)
            sheet.table([Column("quantity", 46), Column("value", 58)], scalars)
            sheet.gap()
        matrices = [(key, _matrix_rows(value)) for key, value in summary.items() if _matrix_rows(value)]
        for key, rows in matrices:
            width = max(len(cell) for row in rows for cell in row)
            lines = [(key, 0, "bold", "black")] + [("[ " + "  ".join(c.rjust(width) for c in row) + " ]", 2,
                                                     "normal", "black") for row in rows]
            sheet.block(lines)
            sheet.gap(0.4)
        if matrices:
            sheet.gap()
        for key, value in summary.items():
            records = _records(value)
            if records:
                sheet.paragraph(f"{key} ({len(records)})", weight="bold", keep_with_next=4)
                _records_table(sheet, records)
                sheet.gap()
        for key, value in summary.items():  # small settings-like mappings (e.g. integrator, parameters)
            if not isinstance(value, dict):
                continue
            fields = {k: v for k, v in value.items() if not isinstance(v, dict | list)}
            if fields and len(fields) <= 40:
                sheet.paragraph(f"{key}: " + ", ".join(f"{k} = {_number(v)}" for k, v in fields.items()), color="0.35")
                sheet.gap(0.4)
        if not result.steps:
            sheet.paragraph("This step reports no calculation steps.")
            continue
        sheet.paragraph("Calculation steps", weight="bold", keep_with_next=4)
        for number, step in enumerate(result.steps, 1):
            lines = [(f"{number:2d}. {step.name}   [{step.equation}]", 0, "bold", "black"),
                     (step.formula, 4, "normal", "black")]
            if step.inputs:
                lines.append((f"with {step.substituted()}", 4, "normal", "0.25"))
            lines.append((f"=> {step.result_text()}", 4, "bold", "black"))
            if step.note:
                lines.append((f"({step.note})", 4, "normal", "0.35"))
            sheet.block(lines)
            sheet.gap(0.5)


def _figure_pages(pdf: PageList, run: DesignRun, footer: str, first_page: int,
                  figure_files: dict[tuple[str, str], str] | None) -> list[str]:
    headings = []
    number = 0
    vectors = getattr(run, "figures_vector", {}) or {}
    for step, figures in run.figures_png.items():
        for name, data in figures.items():
            vector = figure_from_bytes(vectors.get(step, {}).get(name))
            if vector is None and not data.startswith(b"\x89PNG"):  # neither a Figure nor a PNG: stays a file
                continue
            number += 1
            file_name = (figure_files or {}).get((step, name), name)
            heading = FIGURE_HEADING.format(number=number, step=step, name=file_name)
            page_footer = f"{footer}  -  page {first_page + len(headings)}"
            if vector is not None:
                page = _vector_page(vector, heading, page_footer)
            else:
                page = Figure(figsize=A4_LANDSCAPE)
                _page_texts(page, heading, page_footer)
                image = imread(io.BytesIO(data), format="png")
                page.add_artist(_fitted_image(image, page, (0.04, 0.07, 0.92, 0.84)))
            pdf.savefig(page)
            headings.append(heading)
    return headings


def _page_texts(page: Figure, heading: str, footer: str) -> None:
    # Drawn first (lowest zorder), so the heading opens the page's text as a reader extracts it.
    page.text(0.04, 0.965, core_font_text(heading), ha="left", va="top", fontsize=13, fontweight="bold",
              zorder=-100)
    page.text(0.5, 0.02, footer, ha="center", va="bottom", fontsize=7, color="0.4")


def _vector_page(figure: Figure, heading: str, footer: str) -> Figure:
    """The step's own Figure on a landscape A4 page, laid out again below the heading (vector graphics)."""
    figure.set_size_inches(*A4_LANDSCAPE)
    area = (0.04, 0.06, 0.92, 0.86)  # left, bottom, width, height: below the heading, above the footer
    engine = figure.get_layout_engine()
    if isinstance(engine, ConstrainedLayoutEngine):
        engine.set(rect=area)
    else:
        figure.subplots_adjust(left=area[0] + 0.04, bottom=area[1] + 0.04, right=area[0] + area[2],
                               top=area[1] + area[3] - 0.02)
    _page_texts(figure, heading, footer)
    return figure


def _fitted_image(image, page: Figure, box: tuple[float, float, float, float]) -> BboxImage:
    """The PNG as an artist filling ``box`` (figure fractions) at its own aspect ratio (no Axes needed)."""
    left, bottom, width, height = box
    page_w, page_h = page.get_size_inches()
    pixels_h, pixels_w = image.shape[:2]
    scale = min(width * page_w / pixels_w, height * page_h / pixels_h)  # inches per pixel
    shown_w, shown_h = pixels_w * scale / page_w, pixels_h * scale / page_h
    bounds = Bbox.from_bounds(left + (width - shown_w) / 2, bottom + (height - shown_h) / 2, shown_w, shown_h)
    artist = BboxImage(TransformedBbox(bounds, page.transFigure), interpolation="antialiased")
    artist.set_data(image)
    return artist


def _inputs(sheet: SheetWriter, run: DesignRun) -> None:
    from inpipe_design.config.resolved import resolved_rows

    sheet.new_page(INPUTS_HEADING)
    rows = resolved_rows(run.config)
    counts: dict[str, int] = {}
    for row in rows:
        counts[row.category] = counts.get(row.category, 0) + 1
    sheet.paragraph("After --set overrides, SI units. Sources: " +
                    ", ".join(f"{category} {count}" for category, count in sorted(counts.items())) + ".")
    sheet.gap()
    key_width = min(max(20, *(len(row.key) for row in rows)), 50)  # key paths stay on one line
    sheet.table([Column("key", key_width), Column("value", 20), Column("kind", 9),
                 Column("source", sheet.width_chars - key_width - 29 - 6)],
                [[row.key, "(unset)" if row.value is None else row.value_text(), row.category, row.source]
                 for row in rows])


def write_report_pdf(run: DesignRun, path: Path, *,
                     figure_files: dict[tuple[str, str], str] | None = None) -> list[str]:
    """Write the report PDF of ``run`` to ``path``; return the heading of every page, in order."""
    verdict, _ = _verdict(run.passed)
    footer = f"{run.config.name}  |  config {run.config_hash}  |  inpipe-design {__version__}"
    metadata = {
        "Title": f"inpipe-design report: {run.config.name}",
        "Subject": f"{verdict}: {len(run.failed_margins)} of {len(run.margins)} margins fail",
        "Keywords": f"config_hash={run.config_hash}",
        "Creator": f"inpipe-design {__version__}",
    }
    pdf = PageList()  # the pages are placed first, then drawn (report.pages: on several cores where it is safe)
    with matplotlib.rc_context(PDF_FONTS):
        sheet = SheetWriter(pdf, footer)
        _cover(sheet, run)
        _margins(sheet, run)
        _calculation_sheet(sheet, run)
        sheet.flush()
        headings = list(sheet.headings)
        headings += _figure_pages(pdf, run, footer, sheet.page_number + 1, figure_files)
        inputs = SheetWriter(pdf, footer, first_page_number=len(headings) + 1)
        _inputs(inputs, run)
        inputs.flush()
        headings += inputs.headings
    write_pages(pdf.pages, Path(path), metadata)
    return headings
