"""``report.pdf``: opens with a PDF reader and has the expected pages, read back as text with pypdf.

Expected pages follow the issue: a cover (design name, overall verdict, toolkit version, config
hash, date), the margin table with every margin, a calculation sheet for every step with every
calculation step's equation reference, one page per figure file in the folder, and the resolved
inputs with their sources. What "every" means is taken from independent sources: the margins and
calculation steps each step gives on its own (``run_until``), the PNG files in the folder, the
leaves of the resolved config. The reports are the session's contract design runs (tests/conftest.py): a passing
one and a failing what-if run (a 10 kN/m spring).
"""

from __future__ import annotations

import math
import re
from importlib.metadata import version
from pathlib import Path

import pytest
from design_support import steps_alone
from pypdf import PdfReader

from inpipe_design.config import config_hash, config_to_si_dict, load_config
from inpipe_design.pipeline import design as registry
from inpipe_design.report.sheet import Column, SheetWriter

WEAK_SPRING = "spring.stiffness=10 kN/m"


@pytest.fixture(scope="module")
def reports(contract_design_run, contract_whatif_run) -> dict[str, Path]:
    """A passing report and a failing (weak spring) one: the session's two contract design runs."""
    assert contract_design_run.result.exit_code == 0, contract_design_run.result.output
    assert contract_whatif_run.result.exit_code == 1, contract_whatif_run.result.output
    return {"paper": contract_design_run.folder, "weak": contract_whatif_run.folder,
            "path": contract_design_run.path}


def _pages(folder: Path) -> list[str]:
    reader = PdfReader(folder / "report.pdf")
    return [page.extract_text() or "" for page in reader.pages]


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text)


def _leaves(data, prefix=""):
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _leaves(value, f"{prefix}.{key}" if prefix else key)
    elif isinstance(data, list) and data and isinstance(data[0], dict):
        for index, value in enumerate(data):
            yield from _leaves(value, f"{prefix}.{index}")
    else:
        yield prefix


def test_report_opens_with_metadata(reports):
    reader = PdfReader(reports["paper"] / "report.pdf")
    assert len(reader.pages) >= 5
    info = reader.metadata
    assert info.title == "inpipe-design report: contract-robot"
    assert config_hash(load_config(reports["path"])) in info.get("/Keywords", "")


def test_cover_page(reports):
    cover = _pages(reports["paper"])[0]
    assert "Design report: contract-robot" in cover
    assert "Overall: PASS" in cover
    assert config_hash(load_config(reports["path"])) in cover
    assert f"inpipe-design {version('inpipe-design')}" in cover
    assert re.search(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", cover)
    for name in registry.STEP_ORDER:
        assert name in cover


def test_failing_report_says_which_margin(reports):
    cover = _pages(reports["weak"])[0]
    assert "Overall: FAIL" in cover
    assert "FAIL spring.stiffness" in cover
    assert WEAK_SPRING in cover  # the override is on the cover


def test_margin_table_lists_every_margin(reports):
    pages = _pages(reports["paper"])
    margin_text = " ".join(page for page in pages if page.lstrip().startswith("Design margins"))
    margins = [m for alone in steps_alone(reports["path"]).values() for m in alone.margins]
    for margin in margins:
        assert margin.name in margin_text, margin.name
    assert margin_text.count("PASS") >= sum(m.passed for m in margins)
    assert margin_text.count("FAIL") >= sum(not m.passed for m in margins)


def test_calculation_sheet_for_every_step(reports):
    pages = _pages(reports["paper"])
    for step, alone in steps_alone(reports["path"]).items():
        text = _flat(" ".join(p for p in pages if p.lstrip().startswith(f"Calculation sheet: {step}")))
        assert text, f"no calculation sheet for {step}"
        for calc in alone.steps:
            assert _flat(calc.name) in text, (step, calc.name)
            assert _flat(calc.result_text()) in text, (step, calc.result_text())


def test_one_page_per_figure_file(reports):
    pages = _pages(reports["paper"])
    figure_pages = [p for p in pages if p.lstrip().startswith("Figure ")]
    pngs = sorted(p.name for p in reports["paper"].glob("*.png"))
    assert len(figure_pages) == len(pngs) >= 1
    for name in pngs:
        assert any(name in page for page in figure_pages), name


def test_resolved_inputs_with_sources_come_last(reports):
    pages = _pages(reports["paper"])
    assert pages[-1].lstrip().startswith("Resolved inputs and their sources")
    text = _flat(" ".join(p for p in pages if p.lstrip().startswith("Resolved inputs")))
    for key in _leaves(config_to_si_dict(load_config(reports["path"]))):
        assert key in text, key
    assert "paper eq 17: mu_s = 0.8" in text  # a source as written in configs/paper.yaml


def test_page_order(reports):
    headings = [p.lstrip().splitlines()[0] for p in _pages(reports["paper"])]
    kinds = [h.split(":")[0].split(" ")[0] for h in headings]
    order = ["Design", "Calculation", "Figure", "Resolved"]
    positions = [order.index(k) for k in kinds]
    assert positions == sorted(positions)
    assert headings[0].startswith("Design report") and headings[1].startswith("Design margins")


def test_long_table_spans_pages_with_every_row(tmp_path):
    from matplotlib.backends.backend_pdf import PdfPages

    rows = [[f"row-{i:03d}", f"{i * 1.5:g}"] for i in range(200)]
    with PdfPages(tmp_path / "t.pdf") as pdf:
        sheet = SheetWriter(pdf, "footer")
        sheet.new_page("Long table")
        sheet.table([Column("name", 20), Column("value", 10, "right")], rows)
        sheet.flush()
    texts = [page.extract_text() for page in PdfReader(tmp_path / "t.pdf").pages]
    # A4 is 11.69 in; text runs from 0.6 in (heading 0.35 in, table header 1.2 lines) to 0.9 in above the
    # bottom; a line is 7.5 pt x 1.45 = 0.151 in and a row 1.15 lines: floor((10.79 - 1.131 - 0.151) / 0.1737)
    # + 1 = 55 rows a page, so 200 rows take 4 pages.
    assert len(texts) == 4
    joined = " ".join(texts)
    assert all(f"row-{i:03d}" in joined for i in range(200))
    assert all("name" in text for text in texts)  # the header is repeated


def test_sheet_shows_infinite_margins_as_inf_not_none():
    # An infinite gain margin (no phase crossover) is a real result: JSON spells it "inf" (no JSON number is
    # infinite; NaN stays null, "missing"), the sheet prints inf.
    import numpy as np

    from inpipe_design.report.output import to_jsonable
    from inpipe_design.report.pdf import _number

    summary = {"gain_margin": np.float64(np.inf), "crossover": [float("nan"), 2.0]}
    assert to_jsonable(summary) == {"gain_margin": "inf", "crossover": [None, 2.0]}
    shown = to_jsonable(summary, keep_nonfinite=True)
    assert _number(shown["gain_margin"]) == "inf" and _number(shown["crossover"][0]) == "n/a"


# -- embedded fonts, vector figures, the scenario table -----------------------------------------------------------


def _fonts_of(resources, seen: set[int]) -> list:
    """Every font dictionary reachable from a page's resources (form XObjects included)."""
    fonts = []
    if resources is None:
        return fonts
    resources = resources.get_object()
    for font in (resources.get("/Font") or {}).values():
        fonts.append(font.get_object())
    for xobject in (resources.get("/XObject") or {}).values():
        ref = getattr(xobject, "idnum", None)
        obj = xobject.get_object()
        if ref in seen or obj.get("/Subtype") != "/Form":
            continue
        seen.add(ref)
        fonts += _fonts_of(obj.get("/Resources"), seen)
    return fonts


def test_every_font_is_embedded(reports):
    """pdffonts' 'emb yes': each font (a Type0 font through its descendant) has a FontFile, FontFile2 or FontFile3."""
    reader = PdfReader(reports["paper"] / "report.pdf")
    fonts = [font for page in reader.pages for font in _fonts_of(page.get("/Resources"), set())]
    assert fonts
    for font in fonts:
        assert font.get("/Subtype") != "/Type3" or font.get("/CharProcs"), font  # a Type 3 font draws its glyphs
        if font.get("/Subtype") == "/Type3":
            continue
        described = font["/DescendantFonts"][0].get_object() if font.get("/Subtype") == "/Type0" else font
        descriptor = described["/FontDescriptor"].get_object()
        assert {"/FontFile", "/FontFile2", "/FontFile3"} & set(descriptor), f"not embedded: {font.get('/BaseFont')}"


def _image_xobjects(page) -> int:
    xobjects = (page.get("/Resources") or {}).get_object().get("/XObject") or {}
    return sum(1 for x in xobjects.values() if x.get_object().get("/Subtype") == "/Image")


def test_figure_pages_are_vector_drawings(reports):
    """Each figure page strokes its curves as PDF paths (moveto/lineto), not one embedded raster image."""
    reader = PdfReader(reports["paper"] / "report.pdf")
    figure_pages = [page for page in reader.pages if (page.extract_text() or "").lstrip().startswith("Figure ")]
    assert figure_pages
    for page in figure_pages:
        content = page.get_contents().get_data().decode("latin-1")
        linetos = len(re.findall(r"(?m)^-?[\d.]+ -?[\d.]+ l$", content))
        assert linetos > 50, linetos  # a plotted curve is many line segments
        assert re.search(r"(?m)^S$", content)  # ... that are stroked
        assert _image_xobjects(page) == 0


def test_simulate_sheet_shows_the_scenarios_as_a_table(reports):
    """One column per scenario, one row per metric, the values of the simulate step run on its own."""
    pages = _pages(reports["paper"])
    text = "\n".join(p for p in pages if p.lstrip().startswith("Calculation sheet: simulate"))
    scenarios = steps_alone(reports["path"])["simulate"].summary["scenarios"]
    names = [s["name"] for s in scenarios]
    header = next(line for line in text.splitlines() if line.split()[:1] == ["quantity"] and names[0] in line)
    # A wide table is split into column blocks: the first block holds the first scenarios, in order.
    shown = header.split()[1:]
    assert shown == names[:len(shown)] and len(shown) >= 3
    for metric in ("peak_voltage_V", "velocity_settling_time_s", "band_entry_time_s"):
        row = next(line for line in text.splitlines() if line.split()[:1] == [metric]).split()[1:]
        expected = [s["metrics"][metric] for s in scenarios][:len(shown)]
        assert len(row) == len(expected)
        for cell, value in zip(row, expected, strict=True):
            if value is None or not math.isfinite(value):
                assert cell in ("inf", "n/a")
            else:
                assert float(cell) == pytest.approx(value, rel=1e-4)
