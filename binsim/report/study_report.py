"""The layout of a study's ``report.html``: the answer first, the details folded.

The first screen holds the headline: AR per point and method with intervals, the sync gain
with its trend (element ``headline-table``), the main plot (element ``main-plot``: AR vs the
sweep's first axis, or vs instance count when that is the axis or there is none) and the gain
vs instance count. Then difficulty and visible fraction, the other axes, runtime and
correspondence precision (their tables folded), the qualitative figures, and the full
per-point tables folded.
"""

from __future__ import annotations

from html import escape
from pathlib import Path
from typing import Any, Mapping, Sequence

from binsim.report.figures import Figure
from binsim.report.gain_table import correlation_line, gain_table, headline_table
from binsim.report.html import figure_row, folded, write_report
from binsim.report.study_tables import (
    difficulty_table, has_mask_quality, mask_quality_table, method_table, precision_table, prench_points_table,
)
from binsim.report.summary_table import breakdown_table, rotation_precision_table, summary_table
from binsim.report.table import to_html

#: Element ids the browser test looks for in the first viewport.
HEADLINE_TABLE_ID, MAIN_PLOT_ID = "headline-table", "main-plot"


def _lead(results: Mapping[str, Any]) -> str:
    """The sweep's question in one sentence (its description first, when it has one)."""
    s = results["sweep"]
    methods = ", ".join(m["name"] for m in s["methods"])
    axes = " and ".join(a["key"] for a in s["axes"]) or "the base scenario"
    gain = results["gain_methods"]
    question = f"How do {methods} score ({results['ar_kind']}, %) as {axes} vary"
    question += f", and what does synchronisation add (gain = {gain[0]} - {gain[1]} on the same pairs)?" if gain else "?"
    intervals = f" Intervals: {100 * s['confidence']:.0f}% bootstrap over images (pairs of one image resampled together)."
    return (f"{s['description'].strip()} " if s.get("description") else "") + question + intervals


def _pick(figures: Sequence[Figure], *keys: str) -> list[Figure]:
    by_key = {f.key: f for f in figures}
    return [by_key[k] for k in keys if k in by_key]


def write_study_report(path: Path, results: Mapping[str, Any], figures: Sequence[Figure], *, title: str) -> None:
    """Write the study report to ``path``.

    Parameters
    ----------
    results : mapping
        ``results.json`` of :func:`binsim.study.outputs.write_outputs`.
    figures : sequence of Figure
        The plots of :func:`binsim.report.plots.write_plots` and the qualitative figures (keys
        starting with ``qualitative``).
    """
    pooled = results["pooled"]["summaries"]
    keys = [a["key"] for a in results["sweep"]["axes"]]
    main_key = f"axis:{keys[0]}" if keys and keys[0] != "instances" else "ar_vs_instances"
    (main,) = _pick(figures, main_key)
    others = [f for f in figures if (f.key.startswith("axis:") or f.key == "ar_vs_instances") and f.key != main_key]
    qualitative = [f for f in figures if f.key.startswith("qualitative")]
    precision_tables = to_html(precision_table(results))
    sections = [
        ("Headline: AR per point and method, sync gain",
         to_html(headline_table(results), element_id=HEADLINE_TABLE_ID) + f"<p>{escape(correlation_line(results))}</p>"
         + figure_row([main, *_pick(figures, "gain_vs_instances")], first_id=MAIN_PLOT_ID)),
        ("Difficulty and visible fraction",
         figure_row(_pick(figures, "ar_by_difficulty", "ar_vs_visible_fraction"))
         + to_html(difficulty_table(results)) + to_html(gain_table(results))),
    ]
    if has_mask_quality(results):
        sections.append(("AR against mask quality",
                         figure_row(_pick(figures, "ar_vs_mask_iou"))
                         + "<p>Mean IoU and AP50 of the masks the methods saw, against the GT visible masks (GT masks: "
                           "100).</p>" + to_html(mask_quality_table(results))))
    if others:
        sections.append(("Other axes and instance count", figure_row(others)))
    sections.append(("Runtime and correspondence precision",
                     figure_row(_pick(figures, "runtime")) + figure_row(_pick(figures, "precision_vs_instances"))
                     + figure_row(_pick(figures, "precision_vs_rotation"))
                     + folded("Precision per stage and instance count, and per relative rotation (tables, %)",
                              "<p>Right = within the tolerance of the true counterpart (symmetry-aware); chance = random "
                              "targets; ceiling = anchor samples with any right target.</p>" + precision_tables
                              + to_html(rotation_precision_table(pooled)))))
    if qualitative:
        poses = [f for f in qualitative if f.key != "qualitative:correspondences"]
        sections.append(("Qualitative", figure_row(poses) + figure_row(_pick(qualitative, "qualitative:correspondences"))))
    sections.append(("All figures", folded("Per point and method: every AR, ADD(S), RE and TE", to_html(method_table(results)))
                     + folded("Pooled over all points, and per PRENCH difficulty",
                              to_html(summary_table(pooled)) + to_html(breakdown_table(pooled, count_bins=False)))
                     + folded("PRENCH statistics of each point's dataset (binsim stats gives the binned distributions)",
                              to_html(prench_points_table(results)))))
    write_report(path, title=title, lead=_lead(results), sections=sections)
