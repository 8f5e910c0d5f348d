"""Per-method figures of a set of pair records (``metrics.json`` of ``binsim eval``)."""

from __future__ import annotations

from collections import defaultdict
from typing import Any, Sequence

from binsim.eval.scoring import instance_count_bin, summarize, summarize_by
from binsim.records import PairRecord

#: Lower edges of the instance-count bins used in every table (2-2, 3-4, 5-7, ..., 45+).
INSTANCE_COUNT_EDGES = (2, 3, 5, 8, 12, 20, 30, 45)


def method_summaries(records: Sequence[PairRecord]) -> dict[str, dict[str, Any]]:
    """Per method: every figure (:class:`binsim.eval.scoring.Summary` as a dict) overall and per
    PRENCH difficulty, instance-count bin, object and scene."""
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
