"""Draw a report's pages into one PDF, on several cores where that is safe.

The report's pages are built first as matplotlib ``Figure`` objects (cheap: text and artists are only placed); drawing
them is what costs (every glyph of the embedded fonts is laid out one by one). With more than one core, a fork-safe
process (``sim.parallel.fork_allowed``: one thread, a ``fork`` start method) and pypdf installed (the ``[test]`` and
``[report]`` extras), the pages are drawn round-robin by forked children into temporary PDFs in the target's
folder, and pypdf joins them in page order. Otherwise, or when a child fails, the pages are drawn here one after
another, into the same file. Either way every page is drawn by matplotlib's own PDF backend with the same fonts
(each part embeds the subsets its pages use), so the text reads and extracts the same.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import matplotlib
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from inpipe_design.report.sheet import PDF_FONTS
from inpipe_design.sim.parallel import available_cores, fork_allowed

__all__ = ["PageList", "write_pages", "page_workers", "MIN_PAGES_PER_WORKER"]

#: Fewer pages than this a worker are drawn here (forking and joining cost more than they save).
MIN_PAGES_PER_WORKER = 8


class PageList:
    """Collects pages where a ``PdfPages`` would draw them (``savefig``), to be written by :func:`write_pages`."""

    def __init__(self):
        self.pages: list[Figure] = []

    def savefig(self, figure: Figure) -> None:
        self.pages.append(figure)


def page_workers(pages: int) -> int:
    """Processes that draw ``pages`` pages: 1 (this process) unless several cores, pypdf and a fork-safe process."""
    wanted = min(available_cores(), pages // MIN_PAGES_PER_WORKER)
    if wanted < 2 or not fork_allowed():
        return 1
    try:
        import pypdf  # noqa: F401
    except ImportError:
        return 1
    return wanted


def _draw(pages: Sequence[Figure], path: Path, metadata: dict[str, str]) -> None:
    with matplotlib.rc_context(PDF_FONTS), PdfPages(path, metadata=metadata) as pdf:
        for page in pages:
            pdf.savefig(page)


def _side_by_side(pages: Sequence[Figure], path: Path, metadata: dict[str, str], workers: int) -> bool:
    """Draw ``pages`` round-robin in ``workers`` processes and join them into ``path``; False if a worker failed."""
    from pypdf import PdfReader, PdfWriter

    parts = []
    children = []
    try:
        for _ in range(workers):
            fd, name = tempfile.mkstemp(prefix=f".{path.name}.part-", suffix=".pdf", dir=path.parent)
            os.close(fd)
            parts.append(Path(name))
        for worker in range(1, workers):
            pid = os.fork()
            if pid == 0:  # the child draws its pages and leaves at once (no cleanup of the parent's state)
                code = 1
                try:
                    _draw(pages[worker::workers], parts[worker], metadata)
                    code = 0
                finally:
                    os._exit(code)
            children.append(pid)
        _draw(pages[0::workers], parts[0], metadata)
        failed = False
        for pid in children:
            _, status = os.waitpid(pid, 0)
            failed |= not (os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0)
        children = []
        if failed:
            return False
        readers = [PdfReader(part) for part in parts]
        writer = PdfWriter()
        for index in range(len(pages)):
            writer.add_page(readers[index % workers].pages[index // workers])
        writer.add_metadata({f"/{key}": value for key, value in metadata.items()})
        with open(path, "wb") as handle:
            writer.write(handle)
        return True
    finally:
        for pid in children:  # only when drawing here failed: do not leave the children behind
            with contextlib.suppress(OSError):
                os.kill(pid, 9)
                os.waitpid(pid, 0)
        for part in parts:
            with contextlib.suppress(OSError):
                part.unlink()


def write_pages(pages: Sequence[Figure], path: Path, metadata: dict[str, str]) -> None:
    """Draw ``pages`` in order into the PDF ``path`` with ``metadata`` (module docstring)."""
    path = Path(path)
    workers = page_workers(len(pages))
    if workers > 1 and _side_by_side(pages, path, metadata, workers):
        return
    _draw(pages, path, metadata)
