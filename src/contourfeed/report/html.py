"""One self-contained HTML page: tables, text and figures embedded as base64 PNG.

The page has no external resource (no script, no style sheet, no font, no image link), so it
reads offline and can be mailed or archived as one file.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

_STYLE = """
body { font-family: sans-serif; max-width: 64em; margin: 1.5em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.8em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
td.bad { background: #fcc; font-weight: bold; } td.good { background: #dfd; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
figure { margin: 1em 0; } img { max-width: 100%; } figcaption { font-size: 0.9em; color: #555; }
"""


@dataclass
class Table:
    """A table: header names and rows of cells (str or float; a float is formatted)."""

    header: Sequence[str]
    rows: list[Sequence[object]]
    #: (row, column) -> CSS class, e.g. "bad" for a limit exceeded.
    classes: dict[tuple[int, int], str] = field(default_factory=dict)
    digits: int = 4


@dataclass
class Section:
    """A heading with paragraphs, tables, preformatted text and figures, in this order."""

    heading: str
    paragraphs: list[str] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    preformatted: list[str] = field(default_factory=list)
    figures: list[tuple[Path, str]] = field(default_factory=list)


def _cell(value: object, digits: int) -> str:
    if isinstance(value, float):
        return "&ndash;" if not math.isfinite(value) else f"{value:.{digits}g}"
    return html.escape(str(value))


def _table(table: Table) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.header)
    body = []
    for i, row in enumerate(table.rows):
        cells = []
        for j, value in enumerate(row):
            css = table.classes.get((i, j))
            attr = f' class="{css}"' if css else ""
            cells.append(f"<td{attr}>{_cell(value, table.digits)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _figure(path: Path, caption: str) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return (f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def render(title: str, sections: Sequence[Section], intro: str = "") -> str:
    """The page as text."""
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>"]
    if intro:
        parts.append(f"<p>{html.escape(intro)}</p>")
    for section in sections:
        parts.append(f"<h2>{html.escape(section.heading)}</h2>")
        parts += [f"<p>{html.escape(p)}</p>" for p in section.paragraphs]
        parts += [_table(t) for t in section.tables]
        parts += [f"<pre>{html.escape(text)}</pre>" for text in section.preformatted]
        parts += [_figure(path, caption) for path, caption in section.figures]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
