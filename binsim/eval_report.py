"""Figures, tables and files from evaluation records: metrics JSON, BOP results CSV, Markdown."""

from __future__ import annotations

from collections import defaultdict
from typing import Any, Sequence

import numpy as np

from binsim.bop.results_csv import Estimate, format_results_csv
from binsim.eval.scoring import instance_count_bin, summarize, summarize_by
from binsim.records import PairRecord

#: Lower edges of the instance-count bins used in every table (2-2, 3-4, 5-7, ..., 45+).
INSTANCE_COUNT_EDGES = (2, 3, 5, 8, 12, 20, 30, 45)
DIFFICULTIES = ("easy", "medium", "hard")


def method_summaries(records: Sequence[PairRecord]) -> dict[str, dict[str, Any]]:
    """Per method: every figure overall and per difficulty, instance-count bin, object and scene."""
    by_method: dict[str, list] = defaultdict(list)
    for record in records:
        by_method[record.method].append(record.target())
    out = {}
    for method, targets in by_method.items():
        out[method] = {
            "overall": summarize(targets).to_dict(),
            "by_difficulty": {k: v.to_dict() for k, v in summarize_by(targets, "difficulty").items()},
            "by_instance_count": {
                k: v.to_dict()
                for k, v in summarize_by(targets, lambda r: instance_count_bin(r.inst_count, INSTANCE_COUNT_EDGES)).items()
            },
            "by_object": {str(k): v.to_dict() for k, v in summarize_by(targets, "obj_id").items()},
            "by_scene": {str(k): v.to_dict() for k, v in summarize_by(targets, "scene_id").items()},
        }
    return out


def results_csv(records: Sequence[PairRecord], method: str) -> str:
    """BOP19 results CSV of one method's estimates; one time per image (summed over objects)."""
    image_time: dict[tuple[int, int], float] = defaultdict(float)
    seen = set()
    for r in records:
        if r.method == method and r.call not in seen:
            seen.add(r.call)
            image_time[r.image] += r.time_s
    return format_results_csv(
        Estimate(r.scene_id, r.im_id, r.obj_id, 1.0 if r.confidence is None else r.confidence, r.pose_abs,
                 image_time[r.image])
        for r in records if r.method == method and r.pose_abs is not None
    )


def _pct(value: float | None) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{100 * value:.1f}"


def _num(value: float | None, scale: float = 1.0) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{value * scale:.1f}"


def markdown_summary(summaries: dict[str, dict[str, Any]], *, title: str) -> str:
    """The paper's layout (AR, ADD(S), RE, TE; method rows) plus AR per difficulty and count bin."""
    lines = [f"## {title}", "", "| method | pairs | AR | AR_VSD | AR_MSSD | AR_MSPD | AR w/o VSD | ADD(S) | RE mean (deg) | TE mean (mm) |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for method, figures in summaries.items():
        s = figures["overall"]
        lines.append(
            f"| {method} | {s['n_targets']} | {_pct(s['ar'])} | {_pct(s['ar_vsd'])} | {_pct(s['ar_mssd'])} | "
            f"{_pct(s['ar_mspd'])} | {_pct(s['ar_without_vsd'])} | {_pct(s['adds_accuracy'])} | "
            f"{_num(s['re_mean_deg'])} | {_num(s['te_mean_m'], 1000.0)} |"
        )
    lines += ["", "AR (with VSD where evaluated, else AR w/o VSD) per PRENCH difficulty and per instance count:", ""]
    bins = sorted({b for f in summaries.values() for b in f["by_instance_count"]}, key=lambda b: int(b.split("-")[0].rstrip("+")))
    lines.append("| method | " + " | ".join(DIFFICULTIES) + " | " + " | ".join(f"n={b}" for b in bins) + " |")
    lines.append("| --- |" + " ---: |" * (len(DIFFICULTIES) + len(bins)))
    for method, figures in summaries.items():
        ar = lambda s: s["ar"] if s["ar"] is not None else s["ar_without_vsd"]
        cells = [_pct(ar(figures["by_difficulty"][d])) if d in figures["by_difficulty"] else "-" for d in DIFFICULTIES]
        cells += [_pct(ar(figures["by_instance_count"][b])) if b in figures["by_instance_count"] else "-" for b in bins]
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
