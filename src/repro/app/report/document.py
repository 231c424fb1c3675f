"""A small document model both templates render: sections of paragraphs, tables, figures, code.

Building the content once, as data, keeps the HTML and the Markdown report identical in
substance; the templates only decide how each block looks. All text here is plain text --
the HTML template escapes it (jinja2 autoescape) and the Markdown template escapes it with
:func:`md_text` / :func:`md_cell`, so a config value such as ``<script>`` is shown, not run.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Cell", "Table", "Paragraph", "FigureBlock", "Code", "Section", "md_text", "md_cell", "md_code", "fmt"]


@dataclass
class Cell:
    """A table cell: ``text``; ``code`` renders it as code; ``cls`` is a CSS class (verdict colour)."""

    text: str
    cls: str | None = None
    code: bool = False
    strong: bool = False


def cell(value: Any, **kw) -> Cell:
    return value if isinstance(value, Cell) else Cell(str(value), **kw)


@dataclass
class Table:
    columns: list[str]
    rows: list[list[Cell]]
    caption: str | None = None
    compact: bool = False
    id: str | None = None

    def __post_init__(self):
        self.rows = [[cell(c) for c in row] for row in self.rows]


@dataclass
class Paragraph:
    text: str
    cls: str | None = None


@dataclass
class FigureBlock:
    figure: Any  # repro.app.report.figure_canvas.Figure


@dataclass
class Code:
    text: str
    lang: str = ""
    collapsed: bool = False
    summary: str = ""


@dataclass
class Section:
    id: str
    title: str
    blocks: list = field(default_factory=list)
    subsections: list["Section"] = field(default_factory=list)
    grid: bool = False  # lay the section's tables side by side (HTML only)

    def add(self, *blocks) -> "Section":
        self.blocks.extend(b for b in blocks if b is not None)
        return self

    def sub(self, id: str, title: str, **kw) -> "Section":
        s = Section(id, title, **kw)
        self.subsections.append(s)
        return s


# --------------------------------------------------------------------------- formatting


def fmt(value: Any, digits: int = 4) -> str:
    """A number for a table: ``-`` for missing, integers as is, small floats in scientific notation."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value != 0 and abs(value) < 10 ** -(digits - 1):
            return f"{value:.{max(1, digits - 2)}e}"
        return f"{value:.{digits}f}"
    return str(value)


def interval(low: Any, high: Any, digits: int = 3) -> str:
    if low is None or high is None:
        return ""
    return f"[{low:.{digits}f}, {high:.{digits}f}]"


_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>&|#])")
_MD_ENTITY = {"<": "&lt;", ">": "&gt;", "&": "&amp;"}


def md_text(text: Any) -> str:
    """Plain text for Markdown: markup characters escaped, ``<``/``>``/``&`` as entities, one line."""
    text = " ".join(str(text).split())

    def repl(m):
        ch = m.group(1)
        return _MD_ENTITY.get(ch, "\\" + ch)

    return _MD_SPECIAL.sub(repl, text)


def md_code(text: Any) -> str:
    """Inline code span; the fence is longer than any run of backticks inside (CommonMark)."""
    text = " ".join(str(text).split())
    longest = max((len(m) for m in re.findall(r"`+", text)), default=0)
    fence = "`" * (longest + 1)
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    # Pipes end a table cell even inside code spans (GFM): escape them.
    return f"{fence}{pad}{text.replace('|', chr(92) + '|')}{pad}{fence}"


def md_cell(c: Cell) -> str:
    if c.code:
        return md_code(c.text) if c.text else ""
    text = md_text(c.text)
    return f"**{text}**" if c.strong and text else text


def md_fence(text: str) -> str:
    """A fence for a code block longer than any backtick run in ``text``."""
    longest = max((len(m) for m in re.findall(r"`+", text)), default=0)
    return "`" * max(3, longest + 1)
