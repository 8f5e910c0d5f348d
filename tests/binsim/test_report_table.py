"""``binsim.report.table``: one table, three renderers."""

from __future__ import annotations

import csv
import io

import pytest

from binsim.report.table import Column, Table, to_csv, to_html, to_markdown


@pytest.fixture
def table():
    columns = [Column("method", "method"), Column("ar", "AR [CI]", "ci"), Column("te", "TE (mm)", "mm"),
               Column("gain", "gain", "gain"), Column("adds", "ADD(S)", "pct")]
    rows = [["a<b", {"value": 0.5, "low": 0.4, "high": 0.61}, 0.0123, {"value": -0.02, "low": -0.05, "high": 0.01}, 1.0],
            ["c", {"value": float("nan"), "low": float("nan"), "high": float("nan")}, None, None, None]]
    return Table.build(columns, rows)


def test_markdown_formats_by_kind(table):
    lines = to_markdown(table).splitlines()
    assert lines[0] == "| method | AR [CI] | TE (mm) | gain | ADD(S) |"
    assert lines[2] == "| a<b | 50.0 [40.0, 61.0] | 12.3 | -2.0 [-5.0, +1.0] | 100.0 |"
    assert lines[3] == "| c | - | - | - | - |"


def test_html_escapes_and_csv_keeps_raw_values(table):
    assert "<td class='text'>a&lt;b</td><td>50.0 [40.0, 61.0]</td>" in to_html(table) and "<th>AR [CI]</th>" in to_html(table)
    rows = list(csv.DictReader(io.StringIO(to_csv(table))))
    assert list(rows[0]) == ["method", "ar", "ar_low", "ar_high", "te", "gain", "gain_low", "gain_high", "adds"]
    assert float(rows[0]["ar_high"]) == 0.61 and float(rows[0]["te"]) == pytest.approx(12.3)
    assert rows[1]["te"] == "" and rows[1]["gain"] == ""


def test_a_row_of_the_wrong_length_and_an_unknown_kind_are_refused():
    with pytest.raises(ValueError, match=r"table row 0 has 1 cells; expected 2"):
        Table.build([Column("a", "a"), Column("b", "b")], [[1]])
    with pytest.raises(ValueError, match=r"column 'x': kind must be one of"):
        Column("x", "x", "percent")
