"""Text pages for the PDF report: wrapped lines and tables flowing over A4 pages (matplotlib only).

A :class:`SheetWriter` places monospace text top to bottom on ``Figure`` pages and starts a new page
when one is full, repeating a table's header. It knows nothing about designs; ``report/pdf.py`` says
what goes on the pages.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass

from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

__all__ = ["A4_PORTRAIT", "A4_LANDSCAPE", "Column", "SheetWriter", "wrap", "core_font_text", "PDF_FONTS"]

A4_PORTRAIT = (8.27, 11.69)
A4_LANDSCAPE = (11.69, 8.27)
_MARGIN_IN = 0.6
_CHAR_WIDTH_EM = 0.602  # DejaVu Sans Mono advance width per em (1233 / 2048)
PDF_FONTS = {  # rcParams for the whole report, text pages and figures
    "pdf.fonttype": 42,  # TrueType, embedded (subset); the 14 core fonts would not be embedded
    "pdf.use14corefonts": False,
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans"],  # both ship with matplotlib, so every machine embeds the same fonts
    "font.monospace": ["DejaVu Sans Mono"],
    "font.weight": "normal",
    "mathtext.fontset": "dejavusans",
}


# Text is written in ASCII (plus cp1252): the Greek letters and math signs a formula may use are spelled out,
# so that the calculation sheet reads the same as the command line and as text extracted from the PDF.
_SPELLED = str.maketrans({
    "α": "alpha", "β": "beta", "γ": "gamma", "δ": "delta", "ε": "eps", "η": "eta", "θ": "theta",
    "λ": "lambda", "μ": "mu", "ν": "nu", "π": "pi", "ρ": "rho", "σ": "sigma", "τ": "tau", "φ": "phi",
    "ψ": "psi", "ω": "omega", "Δ": "Delta", "Σ": "Sigma", "Ω": "Omega", "Φ": "Phi", "Ψ": "Psi",
    "≥": ">=", "≤": "<=", "≠": "!=", "≈": "~", "√": "sqrt", "∞": "inf", "→": "->", "⋅": "*", "−": "-",
    "∂": "d", "∫": "int", "∑": "sum", "ṁ": "mdot", "×": "x",
})


def core_font_text(text: str) -> str:
    """``text`` with the characters outside cp1252 spelled out (or '?'), as the command line spells them."""
    spelled = str(text).translate(_SPELLED)
    return spelled.encode("cp1252", "replace").decode("cp1252")


def wrap(text: str, width: int) -> list[str]:
    """Wrap ``text`` to ``width`` characters, keeping explicit line breaks; never an empty list."""
    lines: list[str] = []
    for paragraph in str(text).splitlines() or [""]:
        lines += textwrap.wrap(paragraph, width, break_long_words=True, break_on_hyphens=False) or [""]
    return lines


@dataclass(frozen=True)
class Column:
    title: str
    width: int  # characters
    align: str = "left"


class SheetWriter:
    """Flowing monospace text on portrait A4 pages saved into a ``PdfPages`` (or a ``report.pages.PageList``)."""

    def __init__(self, pdf: PdfPages, footer: str, *, size: float = 7.5, first_page_number: int = 1):
        self.pdf = pdf
        self.footer = footer
        self.size = size
        self.page_number = first_page_number - 1
        self.figure: Figure | None = None
        self.y = 0.0
        self.headings: list[str] = []  # the heading of every page written, in order
        self._heading = ""

    @property
    def line_height(self) -> float:
        return self.size * 1.45 / 72.0

    @property
    def width_chars(self) -> int:
        return int((A4_PORTRAIT[0] - 2 * _MARGIN_IN) / (_CHAR_WIDTH_EM * self.size / 72.0))

    def _bottom(self) -> float:
        return A4_PORTRAIT[1] - _MARGIN_IN - 0.3

    def new_page(self, heading: str) -> None:
        """Finish the current page and start one titled ``heading``."""
        self.flush()
        self.figure = Figure(figsize=A4_PORTRAIT)
        self.page_number += 1
        self._heading = heading
        self.headings.append(heading)
        self.y = _MARGIN_IN
        self._text(heading, size=13, weight="bold", family="sans-serif")
        self.y += 0.35
        self.figure.text(0.5, 0.3 / A4_PORTRAIT[1], f"{self.footer}  -  page {self.page_number}",
                         ha="center", va="bottom", fontsize=7, color="0.4")

    def flush(self) -> None:
        if self.figure is not None:
            self.pdf.savefig(self.figure)
            self.figure = None

    def _ensure(self, height: float) -> None:
        if self.figure is None:
            self.new_page(self._heading or "")
        elif self.y + height > self._bottom():
            self.new_page(f"{self._heading} (continued)" if not self._heading.endswith("(continued)")
                          else self._heading)

    def _text(self, text: str, *, x: float = 0.0, size: float | None = None, weight: str = "normal",
              family: str = "monospace", color: str = "black") -> None:
        assert self.figure is not None
        width, height = A4_PORTRAIT
        self.figure.text((_MARGIN_IN + x) / width, 1.0 - self.y / height, core_font_text(text), ha="left",
                         va="top", fontsize=size or self.size, fontweight=weight,
                         family=family, color=color)

    def gap(self, lines: float = 0.6) -> None:
        self.y += lines * self.line_height

    def paragraph(self, text: str, *, indent: int = 0, weight: str = "normal", color: str = "black",
                  size: float | None = None, keep_with_next: int = 0, family: str = "monospace") -> None:
        """Wrapped text; ``keep_with_next`` lines of room are reserved so a heading is not orphaned."""
        scale = (size or self.size) / self.size
        lines = wrap(text, int((self.width_chars - indent) / scale))
        self._ensure((len(lines) + keep_with_next) * self.line_height * scale)
        for line in lines:
            self._text(line, x=indent * _CHAR_WIDTH_EM * self.size / 72.0, weight=weight, color=color, size=size,
                       family=family)
            self.y += self.line_height * scale

    def block(self, lines: Sequence[tuple[str, int, str, str]]) -> None:
        """Lines ``(text, indent, weight, color)`` kept on one page when they fit."""
        wrapped = [(part, indent, weight, color) for text, indent, weight, color in lines
                   for part in wrap(text, self.width_chars - indent)]
        self._ensure(len(wrapped) * self.line_height)
        for text, indent, weight, color in wrapped:
            self._ensure(self.line_height)
            self._text(text, x=indent * _CHAR_WIDTH_EM * self.size / 72.0, weight=weight, color=color)
            self.y += self.line_height

    def table(self, columns: Sequence[Column], rows: Sequence[Sequence[str]],
              colors: Sequence[Sequence[str | None]] | None = None, *, header_row: bool = True,
              details: Sequence[str] | None = None) -> None:
        """A table with wrapped cells; the header is repeated on every page the table spans.

        ``details`` (one per row, may be empty) is printed under its row across the table's width, in grey.
        """
        char = _CHAR_WIDTH_EM * self.size / 72.0
        offsets = [sum(c.width + 2 for c in columns[:i]) for i in range(len(columns))]

        def header() -> None:
            if not header_row:
                return
            self._text(_join([c.title for c in columns], columns), weight="bold")
            self.y += self.line_height
            rule_y = 1.0 - (self.y - 0.25 * self.line_height) / A4_PORTRAIT[1]
            assert self.figure is not None
            self.figure.add_artist(_rule(rule_y, offsets[-1] + columns[-1].width, char))
            self.y += 0.2 * self.line_height

        self._ensure(3 * self.line_height)
        header()
        for row_index, row in enumerate(rows):
            cells = [wrap(cell, column.width) for cell, column in zip(row, columns, strict=True)]
            depth = max(len(c) for c in cells)
            detail = wrap(details[row_index], offsets[-1] + columns[-1].width - 4) \
                if details and details[row_index] else []
            if self.y + (depth + len(detail)) * self.line_height > self._bottom():
                self._ensure(self._bottom())  # forces a new page
                header()
            row_colors = [(colors[row_index][i] if colors else None) for i in range(len(columns))]
            # One text per run of equally coloured cells of a physical line (monospace keeps the columns).
            runs: list[list[int]] = []
            for i in range(len(columns)):
                if runs and row_colors[runs[-1][-1]] == row_colors[i]:
                    runs[-1].append(i)
                else:
                    runs.append([i])
            for line_no in range(depth):
                saved = self.y
                self.y += line_no * self.line_height
                for run in runs:
                    text = _join([cells[i][line_no] if line_no < len(cells[i]) else "" for i in run],
                                 [columns[i] for i in run])
                    if text.strip():
                        color = row_colors[run[0]]
                        self._text(text, x=offsets[run[0]] * char, color=color or "black",
                                   weight="bold" if color else "normal")
                self.y = saved
            self.y += depth * self.line_height
            for line in detail:
                self._text(line, x=4 * char, color="0.35")
                self.y += self.line_height
            self.y += 0.15 * self.line_height


def _align(text: str, column: Column) -> str:
    return text.rjust(column.width) if column.align == "right" else text.ljust(column.width)


def _join(cells: Sequence[str], columns: Sequence[Column]) -> str:
    return "  ".join(_align(cell, column) for cell, column in zip(cells, columns, strict=True)).rstrip()


def _rule(y: float, width_chars: int, char: float):
    from matplotlib.lines import Line2D

    left = _MARGIN_IN / A4_PORTRAIT[0]
    right = (_MARGIN_IN + width_chars * char) / A4_PORTRAIT[0]
    return Line2D([left, right], [y, y], color="0.5", lw=0.6)
