"""The report's document model: every table, paragraph and folded section is built once as one of
these and rendered twice, as Markdown (report.md) and as HTML (index.html), so the two cannot
disagree."""

from __future__ import annotations

import html
import re
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Strong:
    """Emphasised cell text (Markdown ``**…**``, HTML ``<b>``)."""
    text: str


def _cell_md(c) -> str:
    if isinstance(c, Strong):
        return f"**{_cell_md(c.text)}**"
    return str(c).replace("|", "/")


def _inline_html(text) -> str:
    """Escaped text with Markdown's ``code`` marks as <code>."""
    return re.sub(r"`([^`]*)`", r"<code>\1</code>", html.escape(str(text)))


def _cell_html(c) -> str:
    if isinstance(c, Strong):
        return f"<b>{_cell_html(c.text)}</b>"
    return _inline_html(c)


@dataclass(frozen=True)
class Table:
    """A table: header, rows of cells (str or :class:`Strong`), optional HTML row classes and id."""
    head: list
    rows: list
    row_classes: list | None = None
    id: str | None = None

    def markdown(self) -> list[str]:
        return (["| " + " | ".join(self.head) + " |", "|" + "---|" * len(self.head)]
                + ["| " + " | ".join(_cell_md(c) for c in r) + " |" for r in self.rows])

    def html(self) -> str:
        ident = f' id="{self.id}"' if self.id else ""
        classes = self.row_classes or [None] * len(self.rows)
        return (f"<table{ident}><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in self.head) + "</tr>"
                + "".join((f"<tr class={k}>" if k else "<tr>") + "".join(f"<td>{_cell_html(c)}</td>" for c in r)
                          + "</tr>" for r, k in zip(self.rows, classes)) + "</table>")


@dataclass(frozen=True)
class Para:
    """A paragraph (Markdown's ``code`` marks become <code> in HTML)."""
    text: str
    id: str | None = None
    cls: str | None = None

    def markdown(self) -> list[str]:
        return [self.text]

    def html(self) -> str:
        attrs = (f' id="{self.id}"' if self.id else "") + (f" class={self.cls}" if self.cls else "")
        return f"<p{attrs}>{_inline_html(self.text)}</p>"


@dataclass(frozen=True)
class Heading:
    text: str
    level: int = 2

    def markdown(self) -> list[str]:
        return ["#" * self.level + " " + self.text]

    def html(self) -> str:
        return f"<h{self.level}>{html.escape(self.text)}</h{self.level}>"


@dataclass(frozen=True)
class Items:
    """A bulleted list."""
    items: list

    def markdown(self) -> list[str]:
        return [f"- {i}" for i in self.items]

    def html(self) -> str:
        return "<ul>" + "".join(f"<li>{_inline_html(i)}</li>" for i in self.items) + "</ul>"


def blocks_markdown(blocks) -> list[str]:
    """Markdown lines of blocks, each after a blank line."""
    out = []
    for b in blocks:
        out += ["", *b.markdown()]
    return out


def blocks_html(blocks) -> str:
    return "".join(b.html() for b in blocks)


@dataclass(frozen=True)
class Section:
    """A folded section of the details: ``### title`` in Markdown, ``<details>`` in HTML (with
    ``summary`` as its label when given)."""
    title: str
    blocks: list = field(default_factory=list)
    summary: str | None = None
    open: bool = False

    def markdown(self) -> list[str]:
        return [f"### {self.title}", *blocks_markdown(self.blocks)]

    def html(self) -> str:
        return details_block(self.summary or self.title, blocks_html(self.blocks), open_=self.open)


def details_block(summary: str, body: str, open_: bool = False) -> str:
    return f"<details{' open' if open_ else ''}><summary>{html.escape(summary)}</summary>{body}</details>"


def from_parts(parts) -> list:
    """Page blocks from a study's report parts: ("heading", text), ("para", text), ("items", [text]),
    ("table", head, rows) tuples (the studies build those, without importing the report)."""
    make = {"heading": Heading, "para": Para, "items": Items, "table": Table}
    return [make[p[0]](*p[1:]) for p in parts]
