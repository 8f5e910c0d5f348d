"""Write a study's outputs: results.json/.csv/.md, plots/, qualitative/ and report.html."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from assets_procedural.export import json_bytes
from binsim.io.atomic import write_bytes_atomic
from binsim.report import plots, qualitative
from binsim.report.figures import Figure
from binsim.report.study_report import write_study_report
from binsim.report.study_tables import results_markdown, results_table
from binsim.report.table import to_csv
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


def _qualitative_figures(runs: Sequence[PointRun], sweep: Sweep, run_dir: Path, log) -> list[Figure]:
    """Pose contours of the selected pairs (keys ``qualitative:pose_K``) and the triplet's
    correspondences (``qualitative:correspondences``), with captions that say what to read."""
    figures = []
    pool = [r for run in runs for r in run.records if r.method == sweep.qualitative_method]
    run_of = {id(r): run for run in runs for r in run.records}
    for k, record in enumerate(select_pairs(pool, sweep.qualitative_pairs)):
        run = run_of[id(record)]
        png = qualitative.pose_contour_figure(**pose_contour_masks(run.dataset, record),
                                              out_png=run_dir / "qualitative" / f"pose_{k}.png")
        figures.append(Figure(f"qualitative:pose_{k}", f"{sweep.qualitative_method}, {run.point.label}: scene "
                              f"{record.scene_id} image {record.im_id} pair {record.anchor} -> {record.gt_id} "
                              f"({record.difficulty}); GT green, estimate red, anchor blue. Read: where red leaves green, "
                              "the estimate is off.", png))
    data = _triplet_data(runs, sweep, run_dir, log)
    if data is not None:
        png = qualitative.correspondence_figure(data, run_dir / "qualitative" / "correspondences.png",
                                                rng=np.random.default_rng(sweep.seed))
        figures.append(Figure("qualitative:correspondences", f"{sweep.qualitative_method}: correspondences anchor -> "
                              "two instances, one panel per stage in pipeline order (green = right under GT, red = wrong). "
                              "Read: how the share of green grows from stage to stage.", png))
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
    write_study_report(run_dir / "report.html", results, figures, title=f"binsim stress: {sweep.name}")
    return results
