"""Aggregate a sweep's records: AR with bootstrap intervals per point, pooled figures, the gain.

AR is BOP19 AR when VSD is scored, else AR without VSD (mean of AR_MSSD and AR_MSPD). The gain
is AR(``gain.after``) - AR(``gain.before``) of the sweep file on the same pairs, with a paired
bootstrap interval (:mod:`binsim.study.stats`). The achieved visible fraction of a point is the
distribution of the target instances' ``visib_fract`` over its pairs; instance counts are
those of each image's object, whatever the axes. The correspondence precision per stage
(methods that declare their matches) is pooled per instance count. Points' datasets reuse scene
and image ids, so pooled figures know a pair by its point too (and resample a point's image as
its own cluster).
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from binsim.runner.records import PairRecord
from binsim.runner.summaries import correspondence_summary, method_summaries
from binsim.study.stats import bootstrap_mean, image_of, pair_scores, paired_differences, spearman, trend_line
from binsim.study.key_paths import value_label
from binsim.study.run import PointRun
from binsim.study.spec import Sweep

#: Edges of the visible-fraction bins of the pooled AR table (lower edges, last bin closed).
VISIB_EDGES = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
#: Stages of method timings shown (the methods' own stage names; ``total`` left out).
_NOT_A_STAGE = "total"


#: id(record) -> index of the point whose dataset it comes from (points' datasets share
#: scene and image ids, so a pair is known by its point and its :attr:`PairRecord.key`).
PointOf = Mapping[int, int]


def _pair_key(record: PairRecord, point_of: PointOf) -> tuple:
    """(point index, scene, image, object, anchor, gt)."""
    return (point_of[id(record)], *record.key)


def _cluster(pair_key: tuple) -> tuple:
    """The bootstrap's cluster of a :func:`_pair_key`: (point index, scene, image)."""
    return (pair_key[0], *image_of(pair_key[1:]))


def _scores(records: Sequence[PairRecord], point_of: PointOf) -> dict:
    """:func:`_pair_key` -> AR score of each record (one method)."""
    return dict(zip([_pair_key(r, point_of) for r in records], pair_scores([r.target() for r in records])))


def _ar_interval(records, sweep: Sweep, point_of: PointOf, rng) -> dict:
    scores = _scores(records, point_of)
    return bootstrap_mean(list(scores.values()), groups=[_cluster(k) for k in scores], samples=sweep.bootstrap_samples,
                          confidence=sweep.confidence, rng=rng).to_dict()


def _gain(records_by_method: dict, sweep: Sweep, point_of: PointOf, rng) -> tuple[dict | None, list, np.ndarray]:
    """Paired gain interval, the pair keys (:func:`_pair_key`) and the per-pair differences (None
    without both methods)."""
    gain = sweep.gain
    if gain is None or gain.after not in records_by_method or gain.before not in records_by_method:
        return None, [], np.zeros(0)
    keys, diff = paired_differences(_scores(records_by_method[gain.after], point_of),
                                    _scores(records_by_method[gain.before], point_of))
    interval = bootstrap_mean(diff, groups=[_cluster(k) for k in keys], samples=sweep.bootstrap_samples,
                              confidence=sweep.confidence, rng=rng)
    return interval.to_dict(), keys, diff


def _stage_means(records: Sequence[PairRecord]) -> dict[str, float]:
    """Mean seconds per stage over the method calls (one call per image and object)."""
    calls = {(r.scene_id, r.im_id, r.obj_id): r.timings_s for r in records}
    stages = sorted({s for t in calls.values() for s in t if s != _NOT_A_STAGE})
    return {s: float(np.mean([t.get(s, 0.0) for t in calls.values()])) for s in stages}


def _distribution(values) -> dict[str, float]:
    values = np.asarray(values, dtype=np.float64)
    if len(values) == 0:
        return {"n": 0}
    p10, median, p90 = np.percentile(values, [10, 50, 90])
    return {"n": int(len(values)), "mean": float(values.mean()), "p10": float(p10), "median": float(median),
            "p90": float(p90), "min": float(values.min()), "max": float(values.max())}


def _by_method(records: Sequence[PairRecord]) -> dict[str, list]:
    out: dict[str, list] = defaultdict(list)
    for r in records:
        out[r.method].append(r)
    return out


def _grouped(records_by_method: dict, key: Callable[[PairRecord], Any], sweep: Sweep, point_of: PointOf, rng) -> dict:
    """method -> group label -> AR interval."""
    out = {}
    for method, records in records_by_method.items():
        groups: dict[Any, list] = defaultdict(list)
        for r in records:
            groups[key(r)].append(r)
        out[method] = {str(g): _ar_interval(groups[g], sweep, point_of, rng) for g in sorted(groups)}
    return out


def _visib_bin(fraction: float) -> str:
    index = min(int(np.searchsorted(VISIB_EDGES, fraction, side="right")) - 1, len(VISIB_EDGES) - 2)
    return f"{VISIB_EDGES[index]:.1f}-{VISIB_EDGES[index + 1]:.1f}"


def _point_result(run: PointRun, sweep: Sweep, point_of: PointOf, rng) -> dict:
    by_method = _by_method(run.records)
    summaries = method_summaries(run.records)
    gain, _, _ = _gain(by_method, sweep, point_of, rng)
    targets = {(r.scene_id, r.im_id, r.gt_id): r.visib_fract for r in run.records}
    problems = {(r.scene_id, r.im_id, r.obj_id): r.inst_count for r in run.records}
    return {
        "id": run.point.point_id,
        "label": run.point.label,
        "settings": {k: v for k, v in run.point.settings},
        "setting_labels": {k: value_label(v) for k, v in run.point.settings},
        "scenario": run.point.scenario.name,
        "fingerprint": run.point.scenario.fingerprint(),
        "scenes": run.point.scenes,
        "dataset": str(run.dataset),
        "masks": run.point.masks.tag,
        "mask_quality": run.mask_quality,
        "visib_fract": _distribution(list(targets.values())),
        "inst_count": _distribution(list(problems.values())),
        "methods": {
            spec.name: {
                "ar": _ar_interval(by_method[spec.name], sweep, point_of, rng),
                "overall": summaries[spec.name]["overall"] if spec.name in summaries else None,
                "by_difficulty": _grouped({spec.name: by_method[spec.name]}, lambda r: r.difficulty, sweep, point_of,
                                          rng)[spec.name],
                "timings_s": _stage_means(by_method[spec.name]),
            }
            for spec in sweep.methods
        },
        "gain": gain,
    }


def _pooled(runs: Sequence[PointRun], sweep: Sweep, point_of: PointOf, rng) -> dict:
    """Figures over all points: per instance count, difficulty, visible fraction, axis value."""
    records = [r for run in runs for r in run.records]
    by_method = _by_method(records)
    out: dict[str, Any] = {
        "by_inst_count": _grouped(by_method, lambda r: r.inst_count, sweep, point_of, rng),
        "by_difficulty": _grouped(by_method, lambda r: r.difficulty, sweep, point_of, rng),
        "by_visib_bin": _grouped(by_method, lambda r: _visib_bin(r.visib_fract), sweep, point_of, rng),
        "timings_by_inst_count": {
            method: {str(c): _stage_means([r for r in rs if r.inst_count == c])
                     for c in sorted({r.inst_count for r in rs})}
            for method, rs in by_method.items()
        },
        "summaries": method_summaries(records),
        "precision_by_inst_count": {
            method: {str(c): correspondence_summary([r for r in rs if r.inst_count == c])
                     for c in sorted({r.inst_count for r in rs})}
            for method, rs in by_method.items() if any(r.correspondences for r in rs)
        },
    }
    # the instance count of each pair's image (not the axis value): works for every sweep
    _, keys, diff = _gain(by_method, sweep, point_of, rng)
    if keys:
        counts = {_pair_key(r, point_of): r.inst_count for r in by_method[sweep.gain.after]}
        x = np.array([counts[k] for k in keys], dtype=np.float64)
        groups = {}
        images = [_cluster(k) for k in keys]
        for c in sorted(set(x.tolist())):
            chosen = np.flatnonzero(x == c)
            groups[str(int(c))] = bootstrap_mean(diff[chosen], groups=[images[i] for i in chosen],
                                                 samples=sweep.bootstrap_samples, confidence=sweep.confidence,
                                                 rng=rng).to_dict()
        rho, p = spearman(x, diff)
        slope, intercept = trend_line(x, diff)
        out["gain_by_inst_count"] = groups
        out["gain_rank_correlation"] = {"rho": rho, "p": p, "n": int(len(x)), "slope_per_instance": slope,
                                        "intercept": intercept}
    out["by_axis"] = {}
    for axis in sweep.axes:
        labels = [value_label(v) for v in axis.values]
        per_value = {}
        for value, label in zip(axis.values, labels):
            subset = [r for run in runs if dict(run.point.settings)[axis.key] == value for r in run.records]
            per_value[label] = {
                "methods": {m: _ar_interval(rs, sweep, point_of, rng) for m, rs in _by_method(subset).items()},
                "points": [run.point.point_id for run in runs if dict(run.point.settings)[axis.key] == value],
            }
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in axis.values)
        out["by_axis"][axis.key] = {"labels": labels, "numeric": numeric,
                                    "x": [float(v) for v in axis.values] if numeric else None, "values": per_value}
    return out


def aggregate(runs: Sequence[PointRun], sweep: Sweep) -> dict:
    """The machine-readable results of a sweep (written as ``results.json``).

    The bootstrap stream is ``np.random.default_rng(sweep.seed)``, consumed in a fixed order,
    so the same records give the same intervals.
    """
    rng = np.random.default_rng(sweep.seed)
    point_of = {id(r): k for k, run in enumerate(runs) for r in run.records}
    return {
        "sweep": {
            "name": sweep.name, "description": sweep.description, "source": sweep.source, "mode": sweep.mode,
            "axes": [{"key": a.key, "values": [value_label(v) for v in a.values]} for a in sweep.axes],
            "methods": [{"name": m.name, "options": dict(m.options), "tag": m.tag} for m in sweep.methods],
            "seed": sweep.seed, "vsd": sweep.vsd, "bootstrap_samples": sweep.bootstrap_samples,
            "confidence": sweep.confidence,
        },
        "ar_kind": "AR" if sweep.vsd else "AR w/o VSD",
        "gain_methods": None if sweep.gain is None else [sweep.gain.after, sweep.gain.before],
        "points": [_point_result(run, sweep, point_of, rng) for run in runs],
        "pooled": _pooled(runs, sweep, point_of, rng),
    }
