"""The tables of a study (``results.md``, ``results.csv``, the report's sections).

Built from the ``results.json`` mapping of :func:`binsim.study.aggregate.aggregate` as
:class:`binsim.report.table.Table`; the overall figures reuse the summary table's columns
(:mod:`binsim.report.summary_table`), the per-point gain is :mod:`binsim.report.gain_table`.
"""

from __future__ import annotations

from typing import Any, Mapping

from binsim.eval.params import PRENCH_DIFFICULTIES
from binsim.masks.quality import ERROR_COUNTS
from binsim.report.gain_table import correlation_line, gain_table
from binsim.report.prench_stats import stats_table
from binsim.report.summary_table import (
    PRECISION_COLUMNS, SUMMARY_COLUMNS, precision_cells, rotation_precision_table, summary_cells,
)
from binsim.report.table import Column, Table, to_markdown

_POINT = (Column("point", "point"), Column("settings", "settings"))


def method_table(results: Mapping[str, Any]) -> Table:
    """One row per point and method: pairs, AR with its interval and the summary figures."""
    columns = [*_POINT, Column("method", "method"), Column("n_pairs", "pairs"),
               Column("ar", f"{results['ar_kind']} [CI]", "ci"), *SUMMARY_COLUMNS]
    rows = [[point["id"], point["label"], method, figures["ar"]["n"], figures["ar"], *summary_cells(figures["overall"])]
            for point in results["points"] for method, figures in point["methods"].items()]
    return Table.build(columns, rows)


def difficulty_table(results: Mapping[str, Any]) -> Table:
    """Pooled AR per PRENCH difficulty and method, with intervals."""
    by = results["pooled"]["by_difficulty"]
    columns = [Column("method", "method"), *[Column(d, d, "ci") for d in PRENCH_DIFFICULTIES]]
    return Table.build(columns, [[m, *[d.get(k) for k in PRENCH_DIFFICULTIES]] for m, d in by.items()])


def precision_table(results: Mapping[str, Any]) -> Table:
    """Pooled correspondence precision per method, stage and instance count (no rows without matches)."""
    columns = [Column("method", "method"), Column("stage", "stage"), Column("instances", "instances"),
               *PRECISION_COLUMNS]
    rows = [[method, figures["stage"], count, *precision_cells(figures, summary["covisibility"])]
            for method, by_count in results["pooled"]["precision_by_inst_count"].items()
            for count, summary in sorted(by_count.items(), key=lambda item: int(item[0]))
            for figures in summary["stages"]]
    return Table.build(columns, rows)


def prench_points_table(results: Mapping[str, Any]) -> Table:
    """The compact PRENCH statistics of each point's dataset (:mod:`binsim.report.prench_stats`), one column per point."""
    return stats_table([(f"{p['id']} {p['label']}", results["prench_stats"][p["id"]]) for p in results["points"]],
                       compact=True)


def has_mask_quality(results: Mapping[str, Any]) -> bool:
    """Whether any point's methods saw predicted masks."""
    return any(point.get("mask_quality") for point in results["points"])


#: The mask-quality figures of a point (``mask_quality.json``) as columns.
_MASK_COLUMNS = (Column("mask_iou", "mask mean IoU (%)", "pct"), Column("mask_ap50", "mask AP50 (%)", "pct"),
                 *[Column(k, k) for k in ERROR_COUNTS])


def _mask_cells(point: Mapping[str, Any]) -> list:
    quality = point.get("mask_quality")
    if not quality:  # the GT masks
        return [1.0, 1.0, *[0] * len(ERROR_COUNTS)]
    return [quality["mean_iou"], quality["ap50"], *[quality[k] for k in ERROR_COUNTS]]


def mask_quality_table(results: Mapping[str, Any]) -> Table:
    """AR against mask quality: one row per point and method, the masks' figures beside the AR
    (the GT masks count as IoU 1)."""
    columns = [*_POINT, Column("masks", "masks"), *_MASK_COLUMNS, Column("method", "method"),
               Column("ar", f"{results['ar_kind']} [CI]", "ci")]
    rows = [[point["id"], point["label"], point.get("masks", "gt"), *_mask_cells(point), method, figures["ar"]]
            for point in results["points"] for method, figures in point["methods"].items()]
    return Table.build(columns, rows)


def results_table(results: Mapping[str, Any]) -> Table:
    """``results.csv`` (rendered with :func:`binsim.report.table.to_csv`): per point and method, the axis values, the figures, the point's instance
    count and visible fraction, and its gain."""
    axis_keys = [a["key"] for a in results["sweep"]["axes"]]
    columns = [Column("point", "point"), *[Column(k, k) for k in axis_keys], Column("method", "method"),
               Column("n_pairs", "pairs"), Column("ar", "AR", "ci"), *SUMMARY_COLUMNS,
               *[Column(k, k) for k in ("inst_mean", "visib_mean", "visib_p10", "visib_median", "visib_p90")],
               Column("gain", "gain", "gain"), *(_MASK_COLUMNS if has_mask_quality(results) else ())]
    rows = []
    for point in results["points"]:
        v = point["visib_fract"]
        masks = _mask_cells(point) if has_mask_quality(results) else []
        for method, figures in point["methods"].items():
            rows.append([
                point["id"], *[point["setting_labels"][k] for k in axis_keys], method, figures["ar"]["n"],
                figures["ar"], *summary_cells(figures["overall"]), point["inst_count"].get("mean"),
                *[v.get(k) for k in ("mean", "p10", "median", "p90")], point["gain"], *masks,
            ])
    return Table.build(columns, rows)


def results_markdown(results: Mapping[str, Any]) -> str:
    """``results.md``: the method table, the gain table with its correlation, AR per difficulty, the
    points' PRENCH statistics."""
    s = results["sweep"]
    parts = [f"## Sweep {s['name']} ({s['source']})", "",
             f"{results['ar_kind']} and figures in %; intervals: {100 * s['confidence']:.0f}% bootstrap over images "
             f"(pairs of one image resampled together) ({s['bootstrap_samples']} resamples, seed {s['seed']}).", "",
             to_markdown(method_table(results)), "", to_markdown(gain_table(results)), "",
             correlation_line(results), "", "AR per PRENCH difficulty, pooled over the points:", "",
             to_markdown(difficulty_table(results)), "", "PRENCH statistics of each point's dataset:", "",
             to_markdown(prench_points_table(results))]
    if has_mask_quality(results):
        parts += ["", "AR against the quality of the masks the methods saw (mean IoU and AP50 against the GT "
                  "visible masks; docs/masks.md):", "", to_markdown(mask_quality_table(results))]
    precision = precision_table(results)
    if precision.rows:
        parts += ["", "Correspondence precision per stage and instance count, pooled over the points (%):", "",
                  to_markdown(precision), "", "The same per relative rotation of the pair (%):", "",
                  to_markdown(rotation_precision_table(results["pooled"]["summaries"]))]
    return "\n".join(parts) + "\n"
