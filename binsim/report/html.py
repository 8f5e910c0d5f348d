"""A self-contained HTML report (tables + embedded PNGs), readable offline.

The pieces are plain HTML strings: :func:`figure_html` embeds a PNG as base64 with its caption,
:func:`figure_row` sets figures side by side, :func:`folded` hides a block behind a
``<details>`` summary, and :func:`write_report` writes the titled page.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Sequence

from binsim.io.atomic import write_bytes_atomic
from binsim.report.figures import Figure

_STYLE = """
body { font-family: sans-serif; margin: 1em 2em; color: #222; }
h1 { font-size: 1.5em; margin: 0.3em 0; }
h2 { font-size: 1.2em; margin: 1em 0 0.4em; }
p.lead { margin: 0.2em 0 0.6em; }
table { border-collapse: collapse; margin: 0.5em 0; }
th, td { border: 1px solid #bbb; padding: 3px 8px; text-align: right; }
th:first-child, td.text { text-align: left; }
th { background: #eee; }
.row { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }
figure { margin: 0.5em 0; max-width: 100%; }
.row figure { flex: 1 1 0; min-width: 320px; }
figcaption { font-size: 85%; color: #555; max-width: 60em; }
img { max-width: 100%; height: auto; }
details { margin: 0.5em 0; }
summary { cursor: pointer; color: #036; }
"""


def figure_html(figure: Figure, *, element_id: str | None = None) -> str:
    """``<figure>`` with the PNG embedded as base64 and its caption (``element_id``: its ``id``)."""
    data = base64.b64encode(Path(figure.path).read_bytes()).decode()
    ident = f" id='{html.escape(element_id)}'" if element_id else ""
    return (f"<figure{ident}><img src='data:image/png;base64,{data}' alt='{html.escape(figure.key)}'>"
            f"<figcaption>{html.escape(figure.caption)}</figcaption></figure>")


def figure_row(figures: Sequence[Figure], *, first_id: str | None = None) -> str:
    """The figures side by side (wrapping on narrow screens); ``first_id`` names the first one."""
    cells = [figure_html(f, element_id=first_id if k == 0 else None) for k, f in enumerate(figures)]
    return f"<div class='row'>{''.join(cells)}</div>" if cells else ""


def folded(summary: str, body: str) -> str:
    """``body`` behind a closed ``<details>`` element titled ``summary`` (plain text)."""
    return f"<details><summary>{html.escape(summary)}</summary>{body}</details>"


def write_report(path: Path, *, title: str, lead: str, sections: Sequence[tuple[str, str]]) -> None:
    """Write ``path`` (HTML): the title, a lead paragraph (plain text) and titled sections of ready HTML."""
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             f"<style>{_STYLE}</style></head><body><h1>{html.escape(title)}</h1>",
             f"<p class='lead'>{html.escape(lead)}</p>"]
    parts += [f"<section><h2>{html.escape(heading)}</h2>{body}</section>" for heading, body in sections]
    parts.append("</body></html>")
    write_bytes_atomic(Path(path), "\n".join(parts).encode())
