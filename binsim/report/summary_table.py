"""The summary table of an evaluation (the paper's layout) and AR per difficulty and count bin.

Built once as :class:`binsim.report.table.Table` from :func:`binsim.runner.summaries.method_summaries`
figures; ``binsim eval`` renders it as Markdown (``summary.md``), the study report as HTML, and
the study's per-point table reuses its columns.
"""

from __future__ import annotations

from typing import Any, Mapping

from binsim.eval.params import CORRESPONDENCE_TOL_DIAMETER_FRACTION, PRENCH_DIFFICULTIES
from binsim.report.table import Column, Table, to_markdown

#: The overall figures of one summary (:class:`binsim.eval.scoring.Summary` keys), as columns.
SUMMARY_COLUMNS = (
    Column("ar_vsd", "AR_VSD", "pct"),
    Column("ar_mssd", "AR_MSSD", "pct"),
    Column("ar_mspd", "AR_MSPD", "pct"),
    Column("ar_without_vsd", "AR w/o VSD", "pct"),
    Column("adds", "ADD(S)", "pct"),
    Column("re_mean_deg", "RE mean (deg)", "num"),
    Column("te_mean_mm", "TE mean (mm)", "mm"),
)
_SUMMARY_KEYS = ("ar_vsd", "ar_mssd", "ar_mspd", "ar_without_vsd", "adds_accuracy", "re_mean_deg", "te_mean_m")


def summary_cells(summary: Mapping[str, Any] | None) -> list[Any]:
    """Raw cells of :data:`SUMMARY_COLUMNS` for one summary dict (all None without one)."""
    return [None if summary is None else summary.get(k) for k in _SUMMARY_KEYS]


def ar_or_without_vsd(summary: Mapping[str, Any]) -> float | None:
    """AR with VSD where VSD was evaluated, else AR without VSD."""
    return summary["ar"] if summary["ar"] is not None else summary["ar_without_vsd"]


def summary_table(summaries: Mapping[str, Mapping[str, Any]]) -> Table:
    """One row per method: pairs, AR and :data:`SUMMARY_COLUMNS`."""
    columns = [Column("method", "method"), Column("pairs", "pairs"), Column("ar", "AR", "pct"), *SUMMARY_COLUMNS]
    rows = [[method, f["overall"]["n_targets"], f["overall"]["ar"], *summary_cells(f["overall"])]
            for method, f in summaries.items()]
    return Table.build(columns, rows)


def breakdown_table(summaries: Mapping[str, Mapping[str, Any]], *, count_bins: bool = True) -> Table:
    """AR (:func:`ar_or_without_vsd`) per PRENCH difficulty, and per instance-count bin when asked."""
    bins = sorted({b for f in summaries.values() for b in f["by_instance_count"]},
                  key=lambda b: int(b.split("-")[0].rstrip("+"))) if count_bins else []
    columns = [Column("method", "method"), *[Column(d, d, "pct") for d in PRENCH_DIFFICULTIES],
               *[Column(f"n={b}", f"n={b}", "pct") for b in bins]]
    rows = []
    for method, f in summaries.items():
        cells = [ar_or_without_vsd(f["by_difficulty"][d]) if d in f["by_difficulty"] else None for d in PRENCH_DIFFICULTIES]
        cells += [ar_or_without_vsd(f["by_instance_count"][b]) if b in f["by_instance_count"] else None for b in bins]
        rows.append([method, *cells])
    return Table.build(columns, rows)


#: Columns of a correspondence-precision table after its leading label columns.
PRECISION_COLUMNS = (
    Column("pairs", "pairs"), Column("matches", "matches per pair", "num"), Column("precision", "precision", "pct"),
    Column("chance", "chance", "pct"), Column("covisibility", "co-visibility ceiling", "pct"),
)


def precision_cells(stage: Mapping[str, Any], covisibility: float | None) -> list[Any]:
    """Raw cells of :data:`PRECISION_COLUMNS` for one stage summary."""
    return [stage["pairs"], stage["matches"], stage["precision"], stage["chance"], covisibility]


def precision_table(summaries: Mapping[str, Mapping[str, Any]]) -> Table:
    """Correspondence precision per method and stage (pipeline order), in %; no rows when no
    method declares matches."""
    columns = [Column("method", "method"), Column("stage", "stage"), *PRECISION_COLUMNS]
    rows = [[method, figures["stage"], *precision_cells(figures, f["correspondences"]["covisibility"])]
            for method, f in summaries.items() for figures in f["correspondences"]["stages"]]
    return Table.build(columns, rows)


def rotation_precision_table(summaries: Mapping[str, Mapping[str, Any]]) -> Table:
    """Correspondence precision per method, relative-rotation bin (the GT turn between anchor and
    target, symmetry-aware) and stage, in %; no rows when no method declares matches (or the
    summaries predate the bins)."""
    columns = [Column("method", "method"), Column("rotation", "relative rotation (deg)"), Column("stage", "stage"),
               *PRECISION_COLUMNS]
    rows = [[method, label, figures["stage"], *precision_cells(figures, summary["covisibility"])]
            for method, f in summaries.items() for label, summary in f.get("correspondences_by_rotation", {}).items()
            for figures in summary["stages"]]
    return Table.build(columns, rows)


def markdown_summary(summaries: Mapping[str, Mapping[str, Any]], *, title: str) -> str:
    """``summary.md``: the summary table, AR per difficulty and instance-count bin, and the
    correspondence precision of the methods that declare their matches."""
    parts = [
        f"## {title}", "", to_markdown(summary_table(summaries)), "",
        "AR (with VSD where evaluated, else AR w/o VSD) per PRENCH difficulty and per instance count:", "",
        to_markdown(breakdown_table(summaries)),
    ]
    precision = precision_table(summaries)
    if precision.rows:
        parts += ["", "Correspondence precision per stage (right = within "
                  f"{CORRESPONDENCE_TOL_DIAMETER_FRACTION:g} x diameter of the true counterpart, symmetry-aware; "
                  "chance = random targets; ceiling = anchor samples with any right target):", "",
                  to_markdown(precision), "", "The same per relative rotation of the pair:", "",
                  to_markdown(rotation_precision_table(summaries))]
    return "\n".join(parts) + "\n"
