"""One table builder, three renderers: Markdown, HTML and CSV.

A :class:`Table` holds raw cells (numbers in SI units and fractions, ``None`` for missing,
bootstrap intervals as ``{"value", "low", "high"}`` mappings, text) and typed columns. Text
renderers format each cell by its column's kind (percent, degrees, millimetres, intervals);
the CSV renderer writes the raw numbers (fractions in [0, 1], millimetres for ``mm`` columns)
and splits an interval column ``key`` into ``key``, ``key_low`` and ``key_high``.
"""

from __future__ import annotations

import csv
import html
import io
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np


def _finite(value: Any) -> bool:
    return value is not None and np.isfinite(value)


def _pct(value: Any) -> str:
    return f"{100 * value:.1f}" if _finite(value) else "-"


def _one_decimal(value: Any) -> str:
    return f"{value:.1f}" if _finite(value) else "-"


def _mm(value: Any) -> str:
    return f"{1000 * value:.1f}" if _finite(value) else "-"


def _interval(signed: bool) -> Callable[[Any], str]:
    sign = "+" if signed else ""

    def text(interval: Any) -> str:
        if not interval or not _finite(interval["value"]):
            return "-"
        v, lo, hi = (100 * interval[k] for k in ("value", "low", "high"))
        return f"{v:{sign}.1f} [{lo:{sign}.1f}, {hi:{sign}.1f}]"

    return text


#: Column kind -> cell text. ``pct``: fraction shown in %; ``num``: a number with one decimal
#: (degrees, counts); ``mm``: metres shown in mm; ``ci`` / ``gain``: interval of a fraction in %
#: (``gain`` signed).
TEXT = {
    "text": lambda v: "-" if v is None else str(v),
    "pct": _pct,
    "num": _one_decimal,
    "mm": _mm,
    "ci": _interval(False),
    "gain": _interval(True),
}
#: Column kinds written as intervals (three CSV fields).
INTERVAL_KINDS = ("ci", "gain")


@dataclass(frozen=True)
class Column:
    """One column: ``key`` names it in CSV files, ``label`` in Markdown and HTML; ``kind`` in :data:`TEXT`."""

    key: str
    label: str
    kind: str = "text"

    def __post_init__(self):
        if self.kind not in TEXT:
            raise ValueError(f"column {self.key!r}: kind must be one of {sorted(TEXT)}; got {self.kind!r}")


@dataclass(frozen=True)
class Table:
    """Typed columns and rows of raw cells (one per column)."""

    columns: tuple[Column, ...]
    rows: tuple[tuple[Any, ...], ...]

    def __post_init__(self):
        for i, row in enumerate(self.rows):
            if len(row) != len(self.columns):
                raise ValueError(f"table row {i} has {len(row)} cells; expected {len(self.columns)} "
                                 f"({[c.key for c in self.columns]})")

    @classmethod
    def build(cls, columns: Sequence[Column], rows: Sequence[Sequence[Any]]) -> "Table":
        return cls(tuple(columns), tuple(tuple(r) for r in rows))

    def text_rows(self) -> list[list[str]]:
        """Every cell formatted by its column's kind."""
        return [[TEXT[c.kind](cell) for c, cell in zip(self.columns, row)] for row in self.rows]


def to_markdown(table: Table) -> str:
    """A GitHub Markdown table (no trailing newline)."""
    lines = ["| " + " | ".join(c.label for c in table.columns) + " |", "|" + " --- |" * len(table.columns)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in table.text_rows()])


def to_html(table: Table, *, element_id: str | None = None) -> str:
    """An HTML ``<table>`` with escaped cells, text cells of class ``text`` (``element_id``: its ``id``)."""
    head = "".join(f"<th>{html.escape(c.label)}</th>" for c in table.columns)
    cell_tags = ["<td class='text'>" if c.kind == "text" else "<td>" for c in table.columns]
    body = "".join("<tr>" + "".join(f"{tag}{html.escape(cell)}</td>" for tag, cell in zip(cell_tags, row)) + "</tr>"
                   for row in table.text_rows())
    ident = f" id='{html.escape(element_id)}'" if element_id else ""
    return f"<table{ident}><tr>{head}</tr>{body}</table>"


def _csv_cells(column: Column, cell: Any) -> list[Any]:
    if column.kind in INTERVAL_KINDS:
        interval: Mapping = cell or {}
        return [interval.get("value"), interval.get("low"), interval.get("high")]
    if column.kind == "mm":
        return [None if cell is None else 1000.0 * cell]
    return [cell]


def to_csv(table: Table) -> str:
    """CSV text: raw values, intervals split into ``key``, ``key_low``, ``key_high``."""
    header = []
    for c in table.columns:
        header += [c.key, f"{c.key}_low", f"{c.key}_high"] if c.kind in INTERVAL_KINDS else [c.key]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in table.rows:
        writer.writerow([v for c, cell in zip(table.columns, row) for v in _csv_cells(c, cell)])
    return buffer.getvalue()
