"""Write a study's outputs: results.json/.csv/.md, plots/, qualitative/ and report.html."""

from __future__ import annotations

import io
from html import escape as html_escape
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from assets_procedural.export import json_bytes
from binsim.io.atomic import write_bytes_atomic
from binsim.report import plots, qualitative
from binsim.report.gain_table import correlation_line, gain_table
from binsim.report.html import write_report
from binsim.report.study_tables import (
    difficulty_table, has_mask_quality, mask_quality_table, method_table, precision_table, prench_points_table,
    results_markdown, results_table,
)
from binsim.report.summary_table import breakdown_table, rotation_precision_table, summary_table
from binsim.report.table import to_csv, to_html
from binsim.runner.dataset_stats import dataset_stats
from binsim.study.aggregate import aggregate
from binsim.study.qualitative_data import correspondence_data, pose_contour_masks, select_pairs
from binsim.study.run import PointRun, eval_folder
from binsim.study.spec import Sweep


def _triplet_data(runs: Sequence[PointRun], sweep: Sweep, run_dir: Path, log) -> dict | None:
    """Matches of the qualitative method on the smallest image with >= 3 instances, cached next
    to its records (None when no image has 3 instances)."""
    spec = sweep.method(sweep.qualitative_method)
    candidates = [(r.inst_count, run.point.index, r) for run in runs for r in run.records
                  if r.method == spec.name and r.inst_count >= 3]
    if not candidates:
        if log:
            log("no image with >= 3 instances: no correspondence figure")
        return None
    _, index, record = min(candidates, key=lambda c: (c[0], c[1]))
    run = runs[index]
    cache = eval_folder(run_dir, run.point, spec.tag, sweep.vsd) / (
        f"triplet_s{record.scene_id}_i{record.im_id}_o{record.obj_id}.npz")
    if cache.exists():
        with np.load(cache, allow_pickle=False) as stored:
            return dict(stored)
    data = correspondence_data(run.dataset, record.scene_id, record.im_id, record.obj_id, spec.name, dict(spec.options))
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **data)
    write_bytes_atomic(cache, buffer.getvalue())
    return data


def _qualitative_figures(runs: Sequence[PointRun], sweep: Sweep, run_dir: Path, log) -> list[tuple[str, Path]]:
    figures = []
    pool = [r for run in runs for r in run.records if r.method == sweep.qualitative_method]
    run_of = {id(r): run for run in runs for r in run.records}
    for k, record in enumerate(select_pairs(pool, sweep.qualitative_pairs)):
        run = run_of[id(record)]
        png = qualitative.pose_contour_figure(**pose_contour_masks(run.dataset, record),
                                              out_png=run_dir / "qualitative" / f"pose_{k}.png")
        figures.append((f"{run.point.label}: scene {record.scene_id} image {record.im_id} "
                        f"pair {record.anchor} -> {record.gt_id} ({record.difficulty}); "
                        "GT green, estimate red, anchor blue", png))
    data = _triplet_data(runs, sweep, run_dir, log)
    if data is not None:
        png = qualitative.correspondence_figure(data, run_dir / "qualitative" / "correspondences.png",
                                                rng=np.random.default_rng(sweep.seed))
        figures.append((f"{sweep.qualitative_method}: correspondences anchor -> two instances, one panel per "
                        "stage (green = right under GT)", png))
    return figures


def write_outputs(
    sweep: Sweep, runs: Sequence[PointRun], run_dir: Path, *, log: Callable[[str], Any] | None = None
) -> dict:
    """Write results.json/.csv/.md, plots/, qualitative/ and report.html; return the results
    (:func:`binsim.study.aggregate.aggregate` with ``prench_stats``: point id -> the PRENCH statistics
    of the scenes it evaluated, :func:`binsim.runner.dataset_stats.dataset_stats`)."""
    run_dir = Path(run_dir)
    results = {**aggregate(runs, sweep), "prench_stats": {
        run.point.point_id: dataset_stats(run.dataset, scenes=range(run.point.scenes)) for run in runs}}
    write_bytes_atomic(run_dir / "results.json", json_bytes(results))
    write_bytes_atomic(run_dir / "results.csv", to_csv(results_table(results)).encode())
    write_bytes_atomic(run_dir / "results.md", results_markdown(results).encode())
    figures = plots.write_plots(results, run_dir / "plots") + _qualitative_figures(runs, sweep, run_dir, log)
    s = results["sweep"]
    pooled = results["pooled"]["summaries"]
    sections = [
        ("Per point and method", f"<p>{html_escape(results['ar_kind'])} and figures in %; "
                                 f"{100 * s['confidence']:.0f}% bootstrap intervals over images (pairs of one image "
                                 "resampled together).</p>" + to_html(method_table(results))),
        ("Per point: instances, achieved visible fraction, gain",
         to_html(gain_table(results)) + f"<p>{html_escape(correlation_line(results))}</p>"),
        ("AR per difficulty (pooled)", to_html(difficulty_table(results))),
        *([("AR against mask quality", "<p>Mean IoU and AP50 of the masks the methods saw, against the GT visible "
                                       "masks (GT masks: 100).</p>" + to_html(mask_quality_table(results)))]
          if has_mask_quality(results) else []),
        ("Correspondence precision per stage vs instance count (pooled)",
         "<p>Right = within the tolerance of the true counterpart (symmetry-aware); chance = random targets; "
         "ceiling = anchor samples with any right target.</p>" + to_html(precision_table(results))),
        ("Correspondence precision per stage vs relative rotation (pooled)",
         "<p>The GT turn between the anchor and the target, the least over the object's symmetries.</p>"
         + to_html(rotation_precision_table(pooled))),
        ("Pooled over all points", to_html(summary_table(pooled)) + "<p>AR per PRENCH difficulty (overlap with the "
                                   "anchor):</p>" + to_html(breakdown_table(pooled, count_bins=False))),
        ("PRENCH statistics", "<p>Of each point's dataset (the scenes it evaluated); <code>binsim stats</code> "
                              "gives the binned distributions.</p>" + to_html(prench_points_table(results))),
    ]
    write_report(run_dir / "report.html", title=f"binsim stress: {sweep.name}", sections=sections, images=figures)
    return results
