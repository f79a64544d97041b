"""Report pages drawn on several cores are the pages drawn on one: the same text on each page, in order."""

from __future__ import annotations

import os

import pytest
from matplotlib.figure import Figure
from pypdf import PdfReader

from inpipe_design.report import pages as pages_module
from inpipe_design.report.pages import MIN_PAGES_PER_WORKER, PageList, write_pages
from inpipe_design.sim.parallel import fork_allowed

METADATA = {"Title": "pages test", "Keywords": "config_hash=0123"}


def _pages(count: int) -> list[Figure]:
    collected = PageList()
    for number in range(count):
        page = Figure(figsize=(8.27, 11.69))
        page.text(0.1, 0.9, f"page {number + 1} of {count}: " + "x" * (number % 7), family="monospace")
        ax = page.add_subplot(2, 1, 2)
        ax.plot(range(10), [v * number for v in range(10)])
        collected.savefig(page)
    return collected.pages


def _texts(path) -> list[str]:
    reader = PdfReader(path)
    assert reader.metadata.title == "pages test" and reader.metadata["/Keywords"] == "config_hash=0123"
    return [page.extract_text() for page in reader.pages]


@pytest.mark.skipif(not fork_allowed() or (os.cpu_count() or 1) < 2, reason="needs two cores and a safe fork")
def test_pages_drawn_side_by_side_read_as_the_pages_drawn_here(tmp_path, monkeypatch):
    count = 2 * MIN_PAGES_PER_WORKER + 3
    figures = _pages(count)
    monkeypatch.setattr(pages_module, "page_workers", lambda n: 1)
    write_pages(figures, tmp_path / "one.pdf", METADATA)
    monkeypatch.setattr(pages_module, "page_workers", lambda n: 2)
    write_pages(figures, tmp_path / "two.pdf", METADATA)
    one, two = _texts(tmp_path / "one.pdf"), _texts(tmp_path / "two.pdf")
    assert len(one) == len(two) == count
    assert two == one and f"page {count} of {count}" in two[-1]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.pdf", "two.pdf"]  # no part left behind


def test_a_worker_that_fails_leaves_the_pages_to_this_process(tmp_path, monkeypatch):
    figures = _pages(MIN_PAGES_PER_WORKER * 2)
    real_draw = pages_module._draw
    parent = os.getpid()

    def draw(pages, path, metadata):
        if os.getpid() != parent:
            raise RuntimeError("a worker dies")
        real_draw(pages, path, metadata)

    monkeypatch.setattr(pages_module, "_draw", draw)
    if fork_allowed():
        assert pages_module._side_by_side(figures, tmp_path / "r.pdf", METADATA, 2) is False
    monkeypatch.setattr(pages_module, "page_workers", lambda n: 2 if fork_allowed() else 1)
    write_pages(figures, tmp_path / "r.pdf", METADATA)
    assert len(_texts(tmp_path / "r.pdf")) == len(figures)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.pdf"]


def test_few_pages_or_one_core_draw_here(monkeypatch):
    assert pages_module.page_workers(MIN_PAGES_PER_WORKER * 2 - 1) == 1
    monkeypatch.setattr(pages_module, "available_cores", lambda: 1)
    assert pages_module.page_workers(1000) == 1
